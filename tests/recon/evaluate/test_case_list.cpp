#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "recon/evaluate/case_list.h"
#include "recon/train/training_set.h"

using namespace pm;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
};

// The part of `pelvimesh phantom`'s cohort.json that recon/train/training_set.h reads (labels deliberately not 1-2-3
// and not in alphabetical order, so that order and values are both checked).
const char* kCohort = R"({
  "generator": "pelvimesh phantom",
  "labels": {"bladder": 4, "uterus": 7, "rectum": 2},
  "cases": [
    {"id": "P000", "split": "train", "files": {"labels": "P000/labels.nii.gz", "bladder": "P000/bladder.stl",
     "uterus": "P000/uterus.stl", "rectum": "P000/rectum.stl"}},
    {"id": "P001", "split": "test", "files": {"labels": "P001/labels.nii.gz", "bladder": "P001/bladder.stl",
     "uterus": "P001/uterus.stl", "rectum": "P001/rectum.stl"}},
    {"id": "P002", "split": "test", "files": {"labels": "P002/labels.nii.gz", "bladder": "P002/bladder.stl",
     "uterus": "P002/uterus.stl", "rectum": "P002/rectum.stl"}}
  ]
})";

}  // namespace

TEST_CASE("case list: a cohort folder's test split, organs in the cohort's order with its labels") {
  TempDir dir("pelvimesh_test_case_list_cohort");
  dir.write("cohort.json", kCohort);
  for (const char* id : {"P000", "P001", "P002"})
    for (const char* file : {"labels.nii.gz", "bladder.stl", "uterus.stl", "rectum.stl"})
      dir.write(std::string(id) + "/" + file, "");
  const eval::CaseList list = eval::load_cases(dir.path.string());
  REQUIRE(list.scans.size() == 2);
  CHECK(list.organ_count() == 6);
  CHECK(list.scans[0].id == "P001");
  CHECK(list.scans[1].id == "P002");
  CHECK(fs::equivalent(list.scans[0].mask_path, dir.path / "P001/labels.nii.gz"));
  REQUIRE(list.scans[0].organs.size() == 3);
  CHECK(list.scans[0].organs[0].organ == "bladder");
  CHECK(list.scans[0].organs[0].label == 4);
  CHECK(list.scans[0].organs[1].organ == "uterus");
  CHECK(list.scans[0].organs[1].label == 7);
  CHECK(list.scans[0].organs[2].label == 2);
  CHECK(fs::equivalent(list.scans[0].organs[2].truth_path, dir.path / "P001/rectum.stl"));
  const eval::CaseList train_split = eval::load_cases(dir.path.string(), recon::train::Split::train);
  REQUIRE(train_split.scans.size() == 1);
  CHECK(train_split.scans[0].id == "P000");
  CHECK_THROWS_WITH_AS(eval::load_cases(dir.path.string(), recon::train::Split::val),
                       doctest::Contains("no case in its val split"), FileError);
  // The reader's own errors come through (training_set.h names cohort.json).
  dir.write("cohort.json", "{\"cases\": 3}");
  CHECK_THROWS_WITH_AS(eval::load_cases(dir.path.string()), doctest::Contains("cohort.json"), FileError);
  TempDir empty("pelvimesh_test_case_list_empty");
  CHECK_THROWS_WITH_AS(eval::load_cases(empty.path.string()), doctest::Contains("without cohort.json"), FileError);
}

TEST_CASE("case list: a manifest CSV, rows of one mask grouped into a scan, every row unless a split is asked") {
  TempDir dir("pelvimesh_test_case_list_manifest");
  dir.write("a/labels.nii.gz", "");
  dir.write("b/labels.nii.gz", "");
  dir.write("c.nii", "");
  dir.write("truth/bladder.stl", "");
  const std::string csv = dir.write("m.csv",
                                    "mask,label,organ,truth_surface,split\n"
                                    "a/labels.nii.gz,1,bladder,truth/bladder.stl,test\n"
                                    "c.nii, 3 ,prostate,,train\n"
                                    "\n"
                                    "a/labels.nii.gz,2,uterus,,train\n"
                                    "b/labels.nii.gz,2,uterus,,test\n");
  const eval::CaseList list = eval::load_cases(csv);
  REQUIRE(list.scans.size() == 3);
  CHECK(list.organ_count() == 4);
  CHECK(list.scans[0].id == "labels");
  CHECK(list.scans[1].id == "c");
  CHECK(list.scans[2].id == "labels-2");  // the same stem in another folder
  REQUIRE(list.scans[0].organs.size() == 2);
  CHECK(fs::equivalent(list.scans[0].organs[0].truth_path, dir.path / "truth/bladder.stl"));
  CHECK(list.scans[0].organs[1].organ == "uterus");
  CHECK(list.scans[0].organs[1].truth_path.empty());
  CHECK(list.scans[1].organs[0].label == 3);
  CHECK(list.scans[1].organs[0].truth_path.empty());

  const eval::CaseList test_split = eval::load_cases(csv, recon::train::Split::test);
  REQUIRE(test_split.scans.size() == 2);
  CHECK(test_split.scans[0].organs.size() == 1);
  CHECK(test_split.scans[1].id == "labels-2");
  CHECK_THROWS_WITH_AS(eval::load_cases(csv, recon::train::Split::val), doctest::Contains("no case in its val split"), FileError);

  auto fails = [&](const std::string& body, const std::string& message) {
    const std::string bad = dir.write("bad.csv", body);
    CHECK_THROWS_WITH_AS(eval::load_cases(bad), doctest::Contains(message.c_str()), InputError);
  };
  fails("mask,label,organ\nc.nii,1,a\nc.nii,1,b\n", "bad.csv: bad.csv:3: label 1 appears twice");
  fails("mask,label,organ\nc.nii,1,a\nc.nii,2,a\n", "organ 'a' appears twice");
  fails("mask,label,organ\nc.nii,x,prostate\n", "line 2: label 'x' is not a positive integer");  // the reader's
  CHECK_THROWS_AS(eval::load_cases((dir.path / "nothing.csv").string()), FileError);
}
