// Parsing of label selections shared by surface, fit, reconstruct and demo:
//   "3"                      one label
//   "1,2"                    several labels merged into one organ
//   "bladder=1,uterus=2"     named organs, one output each
#pragma once

#include <string>
#include <vector>

#include "recon/reconstruct.h"

namespace pm::cli {

struct Organ {
  std::string name;         // "label3" when unnamed
  std::vector<int> labels;  // merged
};

// --label N[,M...] gives one organ; --labels name=N,... gives one organ per name.
// Throws UsageError on malformed text.
std::vector<Organ> parse_organs(const std::string& label, const std::string& labels);
// --labels name=N,... naming the organs of one patient (reconstruct, demo): as parse_organs, one
// label per organ, and no label given to two organs. Throws UsageError otherwise.
std::vector<recon::OrganRequest> parse_patient_organs(const std::string& labels);

}  // namespace pm::cli
