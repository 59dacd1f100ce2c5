#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "recon/evaluate/case_list.h"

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

// The part of `pelvimesh phantom`'s cohort.json that the list reads (labels deliberately not 1-2-3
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
  const eval::CaseList list = eval::load_cases(dir.path.string());
  REQUIRE(list.scans.size() == 2);
  CHECK(list.organ_count() == 6);
  CHECK(list.scans[0].id == "P001");
  CHECK(list.scans[1].id == "P002");
  CHECK(list.scans[0].mask_path == (dir.path / "P001/labels.nii.gz").string());
  REQUIRE(list.scans[0].organs.size() == 3);
  CHECK(list.scans[0].organs[0].organ == "bladder");
  CHECK(list.scans[0].organs[0].label == 4);
  CHECK(list.scans[0].organs[1].organ == "uterus");
  CHECK(list.scans[0].organs[1].label == 7);
  CHECK(list.scans[0].organs[2].label == 2);
  CHECK(list.scans[0].organs[2].truth_path == (dir.path / "P001/rectum.stl").string());
  CHECK(eval::cases_from_cohort(dir.path.string(), phantom::Split::train).scans.size() == 1);
  CHECK_THROWS_WITH_AS(eval::cases_from_cohort(dir.path.string(), phantom::Split::val),
                       doctest::Contains("no subject in its val split"), FileError);
  dir.write("cohort.json", "{\"cases\": 3}");
  CHECK_THROWS_WITH_AS(eval::load_cases(dir.path.string()), doctest::Contains("not a cohort manifest"), FileError);
  TempDir empty("pelvimesh_test_case_list_empty");
  CHECK_THROWS_WITH_AS(eval::load_cases(empty.path.string()), doctest::Contains("no cohort.json"), FileError);
}

TEST_CASE("case list: a manifest CSV, rows of one mask grouped into a scan, paths relative to the CSV") {
  TempDir dir("pelvimesh_test_case_list_manifest");
  dir.write("a/labels.nii.gz", "");
  dir.write("b.nii", "");
  dir.write("truth/bladder.stl", "");
  const std::string csv = dir.write("m.csv",
                                    "# organs to evaluate\n"
                                    "mask,label,organ,truth_surface\n"
                                    "a/labels.nii.gz,1,bladder,truth/bladder.stl\n"
                                    "b.nii, 3 ,prostate,\n"
                                    "\n"
                                    "a/labels.nii.gz,2,uterus\n");
  const eval::CaseList list = eval::load_cases(csv);
  REQUIRE(list.scans.size() == 2);
  CHECK(list.scans[0].id == "labels");
  CHECK(list.scans[1].id == "b");
  REQUIRE(list.scans[0].organs.size() == 2);
  CHECK(list.scans[0].organs[0].truth_path == (dir.path / "truth/bladder.stl").string());
  CHECK(list.scans[0].organs[1].organ == "uterus");
  CHECK(list.scans[0].organs[1].truth_path.empty());
  CHECK(list.scans[1].organs[0].label == 3);
  CHECK(list.scans[1].organs[0].truth_path.empty());

  auto fails = [&](const std::string& body, const std::string& message) {
    const std::string bad = dir.write("bad.csv", body);
    CHECK_THROWS_WITH_AS(eval::cases_from_manifest(bad), doctest::Contains(message.c_str()), InputError);
  };
  fails("", "empty manifest");
  fails("mask,organ,label\n", "expected the header");
  fails("mask,label,organ\nb.nii,x,prostate\n", "bad.csv:2: label 'x' is not an integer");
  fails("mask,label,organ\nb.nii,0,prostate\n", "outside [1, 32767]");
  fails("mask,label,organ\nb.nii,1,\n", "empty organ name");
  fails("mask,label,organ\nb.nii,1,a\nb.nii,1,b\n", "bad.csv:3: label 1 appears twice");
  fails("mask,label,organ\nb.nii,1,a\nb.nii,2,a\n", "organ 'a' appears twice");
  fails("mask,label,organ\nmissing.nii,1,a\n", "missing.nii: no such file (");
  fails("mask,label,organ\n\"b.nii\",1,a\n", "quoted fields");
  fails("mask,label,organ\nb.nii,1\n", "expected 3 or 4 fields");
  fails("mask,label,organ\n", "lists no organ");
  CHECK_THROWS_AS(eval::load_cases((dir.path / "nothing.csv").string()), FileError);
}
