// Cold-start reconstruction (the paper's "direct optimisation" path and the engine of its
// pseudo-labels): deform a sphere template onto an organ's initial surface by minimising the
// shared objective over the template's vertex positions, in the canonical frame, then map the
// result back to world mm.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "geometry/canonical.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "optim/objective.h"

namespace pm::recon {

enum class Optimizer { adam, sgd_momentum };

// The fit's objective: the paper's terms and weights except the Laplacian weight, raised from
// 0.1 to 2. Measured on the AMOS bladder and uterus and the MSD prostate masks (1000 Adam steps,
// lr 0.01, level 4): native DSC 0.9913 -> 0.9925, 0.9854 -> 0.9879, 0.9936 -> 0.9941 and
// self-intersecting face pairs 41 -> 0, 110 -> 32, 32 -> 0. The paper's objective stays
// selectable (weights.laplacian = 0.1, `pelvimesh fit --laplacian-weight 0.1`).
inline optim::ObjectiveOptions default_fit_objective() {
  optim::ObjectiveOptions o;
  o.weights.laplacian = 2.0;
  return o;
}

struct FitOptions {
  int iterations = 1000;
  int template_level = 4;      // icosphere level: 2562 vertices at 4
  int target_points = 5000;    // sampled once on the initial surface
  optim::ObjectiveOptions objective = default_fit_objective();
  Optimizer optimizer = Optimizer::adam;
  double learning_rate = 0.01;  // Adam; the PyTorch3D recipe uses SGD lr 1.0 momentum 0.9
  double momentum = 0.9;        // SGD only
  std::uint64_t seed = 0;
  int log_every = 0;            // > 0: record the terms (and DSC vs the mask) every k iterations
};

struct FitLogRow {
  int iteration = 0;
  double total = 0, chamfer = 0, edge = 0, laplacian = 0, normal = 0;
  double dsc = -1;  // native DSC vs the mask at this iteration, -1 when not computed
};

struct FitResult {
  geo::Mesh mesh;              // world mm, outward
  geo::Mesh canonical;         // the same in the canonical frame
  geo::CanonicalFrame frame;
  std::vector<FitLogRow> log;
  FitLogRow final_terms;
  int iterations = 0;
  double seconds = 0;
};

// Progress callback: (iteration, total loss); called every iteration when set.
using FitProgress = std::function<void(int, double)>;

// initial  the organ's initial surface in world mm (marching cubes or interpolated)
// mask     the mask it came from, for DSC logging (may be nullptr)
// start    optional canonical start positions for the template (hot start), #V x 3
FitResult fit_template(const geo::Mesh& initial, const FitOptions& options, const geo::Mask* mask = nullptr,
                       const geo::MatX3d* start = nullptr, const FitProgress& progress = {});

}  // namespace pm::recon
