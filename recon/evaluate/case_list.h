// What `pelvimesh evaluate` runs on: scans (one label map each) and the organs in them, grouped
// from the organ cases that recon/train/training_set.h reads (the one reader of phantom cohort
// folders and manifest CSVs `mask,label,organ[,truth_surface][,split]`; its errors name the file
// and the line).
//
// Which cases: `split` when given; without it, a cohort folder's test split and every row of a
// manifest (a manifest without a split column has all its rows in train, training_set.h).
// Grouping: cases naming the same label map are one scan, in order of first appearance; organs
// in case order (a cohort: its "labels" order). Scan ids: the cohort's subject id; for a manifest
// the mask's file stem ("a/P001.nii.gz" -> "P001"), "-2", "-3", ... appended to repeats.
// Errors: InputError naming the source and the case when one scan names an organ or a label
// twice; FileError when the chosen split has no case.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "recon/train/training_set.h"

namespace pm::eval {

struct OrganCase {
  std::string organ;       // name, e.g. "bladder"
  int label = 0;           // its value in the label map
  std::string truth_path;  // true surface (world mm); empty when unknown
};

struct Scan {
  std::string id;         // unique in the list
  std::string mask_path;  // label map (.nii / .nii.gz)
  std::vector<OrganCase> organs;
};

struct CaseList {
  std::string source;  // the cohort folder or manifest given
  std::vector<Scan> scans;
  int organ_count() const;
};

// Groups the cases of `set` (of `split`, or all of them) into scans.
CaseList cases_from_training_set(const recon::train::TrainingSet& set, std::optional<recon::train::Split> split,
                                 bool cohort);
// Reads a cohort folder or a manifest (recon::train::read_training_set) and groups its cases.
CaseList load_cases(const std::string& path, std::optional<recon::train::Split> split = std::nullopt);

}  // namespace pm::eval
