// What `pelvimesh evaluate` runs on: scans (one label map each) and the organs in them, from a
// phantom cohort folder's split or from a manifest CSV.
//
// Cohort folder (recon/phantom/cohort.h): DIR/cohort.json lists the subjects, their split, the
// label map, the true surface of each organ and the organs' labels; the chosen split's subjects
// become scans in manifest order, organs in the cohort's order (bladder, uterus, rectum).
//
// Manifest CSV: a header line `mask,label,organ[,truth_surface]`, then one row per organ; paths
// are relative to the CSV's folder; rows naming the same mask are one scan (in order of first
// appearance). No quoting: a field may not hold a comma or a quote. Blank lines and lines
// starting with '#' are skipped.
//
// Errors are InputError / FileError naming the file (and the line for a bad row): a missing or
// unreadable file, a bad header, a label that is not an integer in [1, 32767], an empty organ
// name, the same organ or label twice in one scan, a split with no subject.
#pragma once

#include <string>
#include <vector>

#include "recon/phantom/cohort.h"

namespace pm::eval {

struct OrganCase {
  std::string organ;       // name, e.g. "bladder"
  int label = 0;           // its value in the label map
  std::string truth_path;  // true surface (world mm); empty when unknown
};

struct Scan {
  std::string id;         // unique in the list: the cohort's subject id, or the mask's file stem
  std::string mask_path;  // label map (.nii / .nii.gz)
  std::vector<OrganCase> organs;
};

struct CaseList {
  std::string source;  // the cohort folder or manifest given
  std::vector<Scan> scans;
  int organ_count() const;
};

CaseList cases_from_cohort(const std::string& dir, phantom::Split split = phantom::Split::test);
CaseList cases_from_manifest(const std::string& csv_path);
// A directory is read as a cohort (its test split), a file as a manifest.
CaseList load_cases(const std::string& path);

}  // namespace pm::eval
