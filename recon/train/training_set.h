// What a network is trained on: organ cases (a mask, its label, the organ's name, optionally the
// true surface) with their split, read from a phantom cohort folder or a user's manifest.
//
//   cohort folder  `pelvimesh phantom` output (recon/phantom/cohort.h): DIR/cohort.json lists
//                  the subjects, their split (train/val/test), label map and true surfaces; one
//                  case per subject and organ of its "labels" object, in that order.
//   manifest CSV   a header row naming the columns, then one case per row:
//                    mask,label,organ[,truth_surface][,split]
//                  paths relative to the CSV's folder; label > 0; organ a name [a-z0-9_-]+ (not
//                  "unknown"); split train, val or test (without the column every row trains
//                  and there is no validation). Blank lines are skipped.
// Every referenced file must exist. Errors name the file and, for a manifest, the line:
//   "cases.csv: line 4: label 'x' is not a positive integer" (FileError).
#pragma once

#include <string>
#include <vector>

namespace pm::recon::train {

enum class Split { train, val, test };
const char* split_name(Split split);

struct TrainingCase {
  std::string id;          // "P007/bladder" (cohort) or "cases.csv:4" (manifest line)
  std::string organ;       // organ name, lower case
  std::string mask;        // label map path (as given, joined to the folder of the manifest)
  int label = 0;
  std::string truth;       // true surface path, empty when unknown
  Split split = Split::train;
};

struct TrainingSet {
  std::string source;               // the folder or CSV it was read from
  std::vector<TrainingCase> cases;  // in file order
  std::vector<std::string> organs;  // distinct organ names in order of first appearance

  std::vector<int> indices(Split split) const;  // cases of a split, in order
  bool all_have_truth(Split split) const;
};

TrainingSet read_cohort(const std::string& dir);
TrainingSet read_manifest(const std::string& csv);
// A folder with cohort.json is a cohort; anything else is read as a manifest.
TrainingSet read_training_set(const std::string& path);

// Throws InputError unless `name` is [a-z0-9_-]+ and not "unknown".
void check_organ_name(const std::string& name);

}  // namespace pm::recon::train
