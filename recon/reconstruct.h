// Hybrid inference (the paper's §2.4 and Fig. 1; ../shared/METHOD.md §1, §8): the organs of one
// patient's label map, each given a hot start by the trained network and refined by the shared
// objective, organs kept apart, checked.
//
// Per organ: make_organ_input (the same input training saw) -> predict_canonical (network
// forward, no gradient recording) -> fit_template from that start for `iterations` steps (the
// cold fit's objective and pipeline: untangling and polish when folds appear) -> world mm.
// Organs of one patient are refined together: each one's objective carries the exclusion term
// (optim/losses/exclusion_loss.h) against the signed distance fields of the organs near it, and
// at the end every pair that could touch is checked for crossing triangles and containment
// (geometry/surface_contacts.h); a contact that still crosses is repaired locally and reported.
// Organs are independent given those fields, so they run in parallel (pm::parallel_for); the
// result does not depend on the thread count.
//
// A start far from the data (the network outside its training domain: real organs start 2-5 mm
// off where phantoms start under 1 mm, or miss a part such as a uterine horn) gets the cold fit's
// budget: after the prediction, the mean symmetric distance and the symmetric HD95 between the
// start surface and the organ's initial surface (the fit's target) are measured, and when the
// mean exceeds far_start_voxels x the mask's voxel size (the edge of a cube of one voxel's
// volume) or the HD95 exceeds far_start_hd95_voxels x it, the refinement runs
// extended_iterations instead of refine.iterations, with the same decay of the rate over them.
// A start that passes both but whose short refinement ends below min_native_dsc against the mask
// (a part of the mask the initial surface, and so the network's input, lacks), or folds (face
// pairs crossing at its end, untangled locally: extend_folded), is refined again with the
// extended budget, through the coarse levels that keep the cold fit fold-free (docs/reconstruct.md).
// An extended run that still ends below min_native_dsc is followed by the cold fit from its own
// start, which replaces it when closer to the mask (cold_fallback): the network's start is then
// dropped, and the organ costs what `pelvimesh fit` costs on top of the extended run.
//
// iterations = 0 returns the network's output as it is (no refinement, untangling or repair):
// the "network alone" of the ablations; its checks are reported all the same. It is never
// extended.
// Throws what make_organ_input throws (FileError naming `source`: a label absent, an empty mask)
// and InputError for an empty organ list, a repeated name or label, iterations < 0, a threshold
// < 0 (far_start_voxels, far_start_hd95_voxels, min_native_dsc) or extended_iterations < 0.
#pragma once

#include <string>
#include <vector>

#include "common/limits.h"
#include "geometry/mesh_checks.h"
#include "recon/fit.h"
#include "recon/hot_start.h"
#include "recon/organ_input.h"

namespace pm::recon {

struct OrganRequest {
  std::string name;  // e.g. "bladder"; a name the model does not know uses its "unknown" slot
  int label = 0;
};

// The refinement from a hot start: the fit's options (its default objective and learning rate),
// no coarse levels (a start replaces them), the rate decaying (cosine) to 0.1 x over the
// iterations (final_lr_factor; measured in docs/reconstruct.md).
FitOptions hot_start_refinement(int iterations = 100);

// The refinement an organ got: `hot` the short one (refine.iterations), `extended` the cold fit's
// budget because its start was far from the data, `cold` the cold fit from its own start (the
// network's start dropped) because the extended run still ended below min_native_dsc and the
// cold fit ended closer to the mask (a higher native DSC: ReconstructOptions::cold_fallback).
enum class RefineSchedule { hot, extended, cold };
const char* schedule_name(RefineSchedule schedule);  // "hot", "extended", "cold"

// Why an organ got the extended schedule (the first rule that held): its start's mean distance or
// HD95 to the data, or its short refinement's native DSC or folds.
enum class ExtendedBy { none, start_mean, start_hd95, native_dsc, folded };
const char* extended_by_name(ExtendedBy reason);  // "", "start_mean", "start_hd95", "native_dsc", "folded"

struct ReconstructOptions {
  FitOptions refine = hot_start_refinement();  // refine.iterations = 0: the network alone
  std::uint64_t seed = 0;                      // input points and refinement samples
  bool separate_organs = true;                 // exclusion term + contact check and repair
  double contact_margin_mm = 0.2;              // half the gap asked for where organs touch
  double neighbour_distance_mm = 10.0;         // organs farther apart (mask boxes) are not neighbours
  // A start whose mean distance to the initial surface exceeds far_start_voxels x the mask's
  // voxel size (cbrt of its volume: 1.35 mm for 0.7 x 0.7 x 5 mm) is refined for
  // extended_iterations (default: the cold fit's 1000). All three thresholds 0: never extended
  // (refine.iterations exactly, e.g. when the user asked for a number of iterations).
  double far_start_voxels = 1.0;
  // ... or whose HD95 to it exceeds far_start_hd95_voxels x the voxel size (a part of the organ
  // the start misses: a uterine horn, a bend of the rectum). 0: not applied.
  double far_start_hd95_voxels = 3.0;
  // A short (hot) refinement whose surface's native DSC against the organ's mask is below this is
  // done again with the extended schedule (a part of the mask the start did not reach in the
  // short budget). 0: never.
  double min_native_dsc = 0.98;
  // ... or that folds: its end has crossing face pairs, which the untangling smooths away locally
  // and the polish pulls back, but farther from the data than a fit that did not fold (the real
  // rectum: 0.417 -> 0.382 mm mean distance to the truth at 8 placements; docs/reconstruct.md).
  bool extend_folded = true;
  int extended_iterations = FitOptions{}.iterations;
  // ... and, when > 0, through this many coarser template levels first, from the start's coarse
  // vertices (FitOptions::coarse_from_start), as the cold fit does from its ellipsoid.
  int extended_coarse_levels = FitOptions{}.coarse_levels;
  // An extended run that still ends below min_native_dsc (the start led the fit into a minimum
  // that misses part of the mask: the real uterus, docs/reconstruct.md) is followed by the cold
  // fit from its own start with the same budget and the cold fit's rerun below min_native_dsc
  // (FitOptions::min_native_dsc; the extended run is then not rerun itself); it replaces the
  // extended run when its native DSC is higher and it leaves no more crossing face pairs. Off:
  // the extended run stays, with its own rerun.
  bool cold_fallback = true;
  // Of each organ's slice interpolation (its initial surface and its neighbours' exclusion
  // field): LimitError beyond.
  double max_voxels = default_max_voxels;
};

struct OrganReconstruction {
  std::string name;
  int label = 0;
  int slot = 0;            // the model's organ slot used
  bool known = true;       // false: organ-agnostic ("unknown") slot
  OrganInput input;        // cleaned mask, initial surface, frame, input points
  geo::MatX3d start;       // the network's prediction, canonical (#V x 3, template order)
  double start_distance_mm = 0;  // mean symmetric distance, start surface <-> initial surface
  double start_hd95_mm = 0;      // symmetric HD95, start surface <-> initial surface
  double far_start_mm = 0;       // the thresholds they were compared with (0: not applied)
  double far_start_hd95_mm = 0;
  bool can_extend = false;       // an extended schedule was possible (thresholds, budgets)
  double hot_native_dsc = 0;     // the hot refinement's native DSC, when it was measured
  int hot_folded_pairs = 0;      // crossing face pairs the hot refinement ended with (untangled), when it ran
  // The cold fallback, when it ran: the native DSC the extended run ended at, the cold fit's,
  // and whether the cold fit was kept (schedule cold).
  struct ColdFallback {
    bool ran = false, kept = false;
    double extended_native_dsc = 0, cold_native_dsc = 0;
  } cold_fallback;
  ExtendedBy extended_by = ExtendedBy::none;
  RefineSchedule schedule = RefineSchedule::hot;  // fit.iterations: the iterations it ran
  // fit.iterations_run counts every refinement iteration run for the organ (hot, extended, their
  // reruns and the cold fallback).
  FitResult fit;           // fit.mesh: the result in world mm (outward); fit.canonical
  geo::MeshReport report;  // of fit.mesh, after any contact repair
  // start: the start's distance to the data (the schedule's choice); checks: the surface checks.
  double seconds_input = 0, seconds_network = 0, seconds_start = 0, seconds_refine = 0, seconds_checks = 0;
  double seconds() const { return seconds_input + seconds_network + seconds_start + seconds_refine + seconds_checks; }
};

// One pair of organs that could touch, after the refinement (and after repair, when needed).
struct OrganContact {
  int a = 0, b = 0;                  // indices into Reconstruction::organs
  int crossing_pairs_refined = 0;    // triangle pairs of a and b that crossed after refinement
  int crossing_pairs = 0;            // ... left in the result (0 unless the repair failed)
  int vertices_moved = 0;            // by the repair
  double max_repair_mm = 0;          // largest move of one vertex by the repair
  bool contained = false;            // one organ inside the other (never repaired: reported)
};

struct Reconstruction {
  std::vector<OrganReconstruction> organs;
  std::vector<OrganContact> contacts;
  double seconds_contacts = 0;
  bool fe_ready() const;  // every organ FE-ready and no contact crossing or contained
};

Reconstruction reconstruct(const geo::LabelMap& labels, const std::vector<OrganRequest>& organs, TrainedModel& model,
                           const ReconstructOptions& options, const std::string& source);

}  // namespace pm::recon
