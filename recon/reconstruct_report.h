// What a reconstruction reports: the JSON summary of `pelvimesh reconstruct` (per organ: output,
// volume, area, native DSC against the mask, checks, iterations, time split; contacts between
// organs; the model's identity) and the refinement's convergence log as CSV.
#pragma once

#include <string>
#include <vector>

#include "common/json.h"
#include "recon/reconstruct.h"

namespace pm::recon {

struct ReconstructTimes {
  double read = 0;  // model and label map
  double tets = 0;  // tetrahedral model, when made
};

// outputs[k]: the file organ k is written to ("" when none).
Json reconstruction_json(const Reconstruction& r, const TrainedModel& model, const std::string& input,
                         const std::vector<std::string>& outputs, const ReconstructTimes& times);

// organ,iteration,total,chamfer,edge,laplacian,normal,dsc: one row per logged refinement step.
std::string convergence_csv(const Reconstruction& r);

// One line per problem worth a warning: a result that is not FE-ready, organs still crossing or
// one inside another, contacts repaired, folds untangled.
std::vector<std::string> reconstruction_warnings(const Reconstruction& r);

}  // namespace pm::recon
