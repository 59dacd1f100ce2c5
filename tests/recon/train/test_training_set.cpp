#include <doctest/doctest.h>

#include <filesystem>

#include "common/error.h"
#include "common/file_io.h"
#include "recon/train/training_set.h"
#include "tests/support/synthetic_set.h"

using namespace pm;
namespace train = pm::recon::train;
namespace fs = std::filesystem;

namespace {

// The manifest with its data rows replaced by `rows`.
std::string manifest_with(const test::SyntheticSet& s, const std::string& name, const std::string& text) {
  const std::string path = (fs::path(s.dir) / name).string();
  write_file_atomic(path, text);
  return path;
}

void fails_with(const std::string& path, const std::string& what) {
  try {
    (void)train::read_training_set(path);
    FAIL("expected a FileError");
  } catch (const FileError& e) {
    INFO(e.what());
    CHECK(e.file().rfind(path, 0) == 0);  // the file, or cohort.json in the folder
    CHECK(std::string(e.what()).find(what) != std::string::npos);
  }
}

}  // namespace

TEST_CASE("manifest: cases in file order, paths relative to the CSV, organs in order of appearance") {
  const test::SyntheticSet s = test::synthetic_set("set", 3, 1);
  const train::TrainingSet set = train::read_training_set(s.csv);
  REQUIRE(set.cases.size() == 4);
  CHECK(set.organs == std::vector<std::string>{"round", "long"});
  CHECK(set.cases[1].organ == "long");
  CHECK(set.cases[1].label == 2);
  CHECK(fs::equivalent(set.cases[1].mask, fs::path(s.dir) / "case1.nii.gz"));
  CHECK(fs::equivalent(set.cases[1].truth, fs::path(s.dir) / "case1.stl"));
  CHECK(set.cases[3].split == train::Split::val);
  CHECK(set.indices(train::Split::train) == std::vector<int>{0, 1, 2});
  CHECK(set.all_have_truth(train::Split::val));
  CHECK(set.cases[2].id == "cases.csv:4");
  // Without a split column every row trains; upper-case organ names are folded.
  const std::string plain = manifest_with(s, "plain.csv", "organ,label,mask\nRound,1,case0.nii.gz\n\nlong,2,case1.nii.gz\n");
  const train::TrainingSet p = train::read_training_set(plain);
  REQUIRE(p.cases.size() == 2);
  CHECK(p.cases[0].organ == "round");
  CHECK(p.cases[1].split == train::Split::train);
  CHECK(p.cases[1].truth.empty());
  CHECK_FALSE(p.all_have_truth(train::Split::train));
}

TEST_CASE("manifest: a bad row is named by file and line") {
  const test::SyntheticSet s = test::synthetic_set("bad", 2, 0);
  const std::string header = "mask,label,organ,truth_surface,split\n";
  fails_with(manifest_with(s, "a.csv", header + "case0.nii.gz,x,round,,train\n"), "line 2: label 'x' is not a positive integer");
  fails_with(manifest_with(s, "b.csv", header + "case0.nii.gz,1,round,,train\ncase1.nii.gz,0,long,,train\n"),
             "line 3: label '0'");
  fails_with(manifest_with(s, "c.csv", header + "missing.nii.gz,1,round,,train\n"), "line 2: the mask");
  fails_with(manifest_with(s, "d.csv", header + "case0.nii.gz,1,round,nothere.stl,train\n"), "line 2: the true surface");
  fails_with(manifest_with(s, "e.csv", header + "case0.nii.gz,1,round,,later\n"), "line 2: split 'later'");
  fails_with(manifest_with(s, "f.csv", header + "case0.nii.gz,1,unknown,,train\n"), "line 2: 'unknown' is reserved");
  fails_with(manifest_with(s, "g.csv", header + "case0.nii.gz,1,round\n"), "line 2: 3 fields, the header has 5");
  fails_with(manifest_with(s, "h.csv", "mask,label,organ,colour\n"), "line 1: unknown column 'colour'");
  fails_with(manifest_with(s, "i.csv", "mask,organ\n"), "line 1: the header must name the columns mask, label and organ");
  fails_with(manifest_with(s, "j.csv", header), "no cases after the header");
  fails_with(manifest_with(s, "k.csv", ""), "empty manifest");
  fails_with((fs::path(s.dir) / "absent.csv").string(), "");
  fails_with(s.dir, "without cohort.json");
}

TEST_CASE("cohort folder: one case per subject and organ of cohort.json, its split, true surfaces") {
  const test::SyntheticSet s = test::synthetic_set("cohort", 2, 0);
  // A cohort.json as `pelvimesh phantom` writes it, over the synthetic files.
  write_file_atomic((fs::path(s.dir) / "cohort.json").string(), R"({
  "generator": "pelvimesh phantom",
  "labels": {"round": 1, "long": 2},
  "cases": [
    {"id": "P000", "split": "train", "files": {"labels": "case0.nii.gz", "round": "case0.stl", "long": "case1.stl"}},
    {"id": "P001", "split": "test", "files": {"labels": "case1.nii.gz", "round": "case0.stl", "long": "case1.stl"}}
  ]
})");
  const train::TrainingSet set = train::read_training_set(s.dir);
  REQUIRE(set.cases.size() == 4);
  CHECK(set.organs == std::vector<std::string>{"round", "long"});
  CHECK(set.cases[1].id == "P000/long");
  CHECK(set.cases[1].label == 2);
  CHECK(fs::equivalent(set.cases[1].mask, fs::path(s.dir) / "case0.nii.gz"));
  CHECK(fs::equivalent(set.cases[1].truth, fs::path(s.dir) / "case1.stl"));
  CHECK(set.cases[3].split == train::Split::test);
  write_file_atomic((fs::path(s.dir) / "cohort.json").string(),
                    R"({"labels": {"round": 1}, "cases": [{"id": "P000", "split": "train", "files": {"labels": "gone.nii.gz"}}]})");
  fails_with(s.dir, "P000/round: the label map");
  write_file_atomic((fs::path(s.dir) / "cohort.json").string(), R"({"labels": {"round": 1}, "cases": [{"id": "P000"}]})");
  try {
    (void)train::read_training_set(s.dir);
    FAIL("expected a FileError");
  } catch (const FileError& e) {
    CHECK(std::string(e.what()).find("cohort.json: JSON: missing key 'split'") != std::string::npos);
  }
}
