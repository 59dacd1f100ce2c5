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
#include "recon/initial_surface.h"

namespace pm::recon {

enum class Optimizer { adam, sgd_momentum };

// The shape the template starts from (cold start, canonical frame).
//   sphere     the unit icosphere (the paper)
//   ellipsoid  the icosphere stretched along the principal axes of the initial surface and moved
//              to its centroid (semi-axes sqrt(3 lambda_k), lambda_k the eigenvalues of the
//              covariance of the target points: exact for an ellipsoidal organ)
enum class FitStart { sphere, ellipsoid };

// The fit's objective: the paper's terms and weights except the Laplacian weight, raised from
// 0.1 to 2 (fewer folds, higher native DSC; measured in docs/fit.md). The paper's objective stays
// selectable (weights.laplacian = 0.1, `pelvimesh fit --laplacian-weight 0.1`).
inline optim::ObjectiveOptions default_fit_objective() {
  optim::ObjectiveOptions o;
  o.weights.laplacian = 2.0;
  return o;
}

// The initial surface the template is fitted to: the shape-based slice interpolation of the mask
// rather than its plain marching cubes, whose staircase the chamfer term otherwise reproduces
// (closer to the true surfaces; docs/fit.md). Plain marching cubes stays selectable.
inline constexpr SurfaceMethod default_fit_target = SurfaceMethod::slice_interpolation;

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
  // Called at every logged iteration (and with the output) with the current surface in world mm,
  // e.g. to follow the distance to a known true surface (convergence curves); may be empty.
  std::function<void(int iteration, const geo::Mesh& world)> log_observer;
  // Start and schedule (beyond the paper, which starts from the unit sphere at the fine level).
  // Coarse-to-fine: fit the icosphere `coarse_levels` levels below template_level first, then
  // subdivide (new vertices at the midpoints of their parents) and go on. The fine level gets
  // half the iterations, the coarse levels share the rest equally. Both are ignored with a hot
  // start. Chosen for robustness: fewer folds and closer to the truth on elongated organs
  // (docs/fit.md).
  FitStart start_shape = FitStart::ellipsoid;
  int coarse_levels = 2;
  // Self-intersections: at the end (and every `untangle_every` iterations when > 0) intersecting
  // face pairs are looked for and smoothed away locally (geo::untangle). Checking only at the end
  // is the default: periodic untangling let folds recur (docs/fit.md).
  bool untangle = true;
  int untangle_every = 0;
  // Polish: after an untangling at the end, this many more steps of the fine level from the
  // untangled positions (Adam, fresh moments, learning_rate x polish_lr_scale) pull the smoothed
  // patch back onto the target; the result is untangled again if needed and kept only when free
  // of self-intersections (measured in docs/fit.md).
  int polish_iterations = 100;
  double polish_lr_scale = 0.1;
  // The other organs of the same patient to stay out of (optim/losses/exclusion_loss.h; null:
  // none); make_fit_target puts them in the target.
  std::shared_ptr<const optim::ExclusionFields> exclusion;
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
  int self_intersections_fitted = 0;   // face pairs found over the run (during it and at the end)
  int self_intersections = 0;          // face pairs left in the result (0: none)
  int untangle_events = 0;             // times untangling was needed
  bool polished = false;               // the polish after the final untangling was kept
  int untangled_vertices = 0;          // vertex moves of untangling, summed over the events
  double untangle_displacement = 0;    // largest move of one untangling, canonical units
  double seconds = 0;
};

// What a template is fitted to, built once per organ: the canonical frame of the initial surface
// (geo::CanonicalFrame::of its vertices) and the objective's target in that frame. The one
// function that the cold fit, training stage 2 and hot-start refinement call, so that every phase
// fits the same data. `initial` is the organ's initial surface in world mm; `mask` the cleaned
// mask it came from (may be nullptr; for data terms that read the mask); `rng` draws the
// target samples (fit_template passes its own stream, seeded by options.seed).
struct FitTarget {
  geo::CanonicalFrame frame;
  optim::Target target;
};
FitTarget make_fit_target(const geo::Mesh& initial, const geo::Mask* mask, const FitOptions& options, Rng& rng);

// Progress callback: (iteration, total loss); called every iteration when set.
using FitProgress = std::function<void(int, double)>;

// initial  the organ's initial surface in world mm (marching cubes or interpolated)
// mask     the mask it came from, for DSC logging (may be nullptr)
// start    optional canonical start positions for the template (hot start), #V x 3; it replaces
//          start_shape and coarse_levels
// The final objective terms (final_terms) are those of the output positions (after untangling
// and polishing).
FitResult fit_template(const geo::Mesh& initial, const FitOptions& options, const geo::Mask* mask = nullptr,
                       const geo::MatX3d* start = nullptr, const FitProgress& progress = {});

}  // namespace pm::recon
