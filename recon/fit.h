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

// The fit's objective (docs/fidelity.md): chamfer + 0.1 edge (eq. 4: the spread of the edge
// lengths) + 0.175 unsquared uniform Laplacian (PyTorch3D's) + 0.01 normal consistency between
// neighbouring faces. The paper's normal term (alignment with the normal of the nearest target
// point) is off: on a staircase target it copies the terraces' normals into the surface. The
// edge term is a tenth of the paper's (session 13): at 1 it holds the vertices at even spacing
// where the organ bends sharply; the Laplacian's weight rose from 0.1 to keep the bladders as
// smooth. The paper's objective stays selectable (paper_objective(), `pelvimesh fit
// --paper-objective`).
inline optim::ObjectiveOptions default_fit_objective() {
  optim::ObjectiveOptions o;
  o.weights.edge = 0.1;
  o.weights.laplacian = 0.0;
  o.weights.laplacian_norm = 0.175;
  o.weights.normal = 0.0;
  o.weights.normal_consistency = 0.01;
  return o;
}

// The default fit's objective of sessions 7-12: edge 1 and unsquared Laplacian 0.1, kept for
// comparisons (bench_fidelity's "fit session-7 weights").
inline optim::ObjectiveOptions session7_fit_objective() {
  optim::ObjectiveOptions o = default_fit_objective();
  o.weights.edge = 1.0;
  o.weights.laplacian_norm = 0.1;
  return o;
}

// The paper's objective (eq. 3-7): chamfer + 1.0 edge + 0.1 Laplacian + 0.01 normal.
inline optim::ObjectiveOptions paper_objective() { return optim::ObjectiveOptions{}; }

// The objective of the previous default fit (session 4): the paper's, Laplacian weight 2, fitted
// to the slice interpolation (FitData::initial_surface); kept for comparisons.
inline optim::ObjectiveOptions interpolation_fit_objective() {
  optim::ObjectiveOptions o;
  o.weights.laplacian = 2.0;
  return o;
}

// The initial surface the template starts from and whose frame it is fitted in: the shape-based
// slice interpolation of the mask (handles removed). Plain marching cubes stays selectable.
inline constexpr SurfaceMethod default_fit_target = SurfaceMethod::slice_interpolation;

// What the chamfer term's target points are sampled on (make_fit_target):
//   mask_staircase   the marching-cubes surface of the cleaned mask itself, handles kept: it passes
//                    through every slice's contour, and its 5 mm terraces lie symmetrically about
//                    a smooth organ, so a smooth template fitted to it averages them out; where the
//                    mask has a handle the genus-0 template decides locally (a small web over a
//                    narrow tunnel) instead of a closing that fills a whole cleft
//   initial_surface  the initial surface (slice interpolation or marching cubes, handles removed):
//                    biased inwards between slices (chords) and at the ends (flat caps)
// Without a mask, the initial surface is used.
enum class FitData { mask_staircase, initial_surface };

struct FitOptions {
  int iterations = 1000;
  int template_level = 4;      // icosphere level: 2562 vertices at 4
  int target_points = 20000;   // sampled once on the target surface (FitData)
  FitData data = FitData::mask_staircase;
  optim::ObjectiveOptions objective = default_fit_objective();
  Optimizer optimizer = Optimizer::adam;
  double learning_rate = 0.01;  // Adam; the PyTorch3D recipe uses SGD lr 1.0 momentum 0.9
  // The fine level's rate decays (cosine, optim::CosineSchedule) from learning_rate to
  // learning_rate x this over its iterations; 1: constant (the paper). 0.1: closer to the truth
  // on 17 of 18 organ placements, never more than 0.001 mm farther (docs/fidelity.md).
  double final_lr_factor = 0.1;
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
  // With a start (hot start): false, the start is refined at the template's level alone; true,
  // the coarse levels run too, from the start's vertices of the first level (the icosphere keeps
  // a coarse level's vertices first), as a cold fit would from its ellipsoid (a start far from
  // the data: recon/reconstruct.h, extended schedule).
  bool coarse_from_start = false;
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
  // A fit that ends below this native DSC against its mask has not converged onto what the mask
  // knows: it is run again from the same start with retry_factor x the iterations (same seed,
  // same schedule stretched), and the rerun is kept unless its DSC is lower or it leaves more
  // self-intersections. Needs the mask; 0: never, above 1: always. On the real uterus this is what reaches 0.98 at
  // every placement (docs/fidelity.md); on the phantoms the default fit never ends below it.
  double min_native_dsc = 0.98;
  double retry_factor = 2.0;
};

struct FitLogRow {
  int iteration = 0;
  double total = 0, chamfer = 0, edge = 0, laplacian = 0, normal = 0;
  double dsc = -1;  // native DSC vs the mask at this iteration, -1 when not computed
  double laplacian_norm = 0, normal_consistency = 0;
};

// The convergence log as CSV (pelvimesh fit and reconstruct --log): a header, then one row per
// logged iteration of each named organ: the total, every term (0 when off) and the DSC vs the mask
// (empty when not computed).
std::string convergence_csv_header();
std::string convergence_csv_rows(const std::string& organ, const std::vector<FitLogRow>& log);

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
  double seconds = 0;                  // both runs when retried
  // FitOptions::min_native_dsc: whether the first run ended below it and was run again.
  struct Retry {
    bool ran = false;               // the first run ended below min_native_dsc
    bool kept = false;              // the rerun is the result (else the first run is)
    double first_native_dsc = -1;   // the first run's native DSC (when ran)
    int iterations = 0;             // the rerun's iterations (when ran)
  } retry;
  int iterations_run = 0;  // every iteration run, both runs when retried (iterations: the result's)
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

// The iterations of the rerun below FitOptions::min_native_dsc: retry_factor x iterations.
int retry_iterations(const FitOptions& options);

// Progress callback: (iteration, total loss); called every iteration when set.
using FitProgress = std::function<void(int, double)>;

// initial  the organ's initial surface in world mm (marching cubes or interpolated)
// mask     the mask it came from, for DSC logging (may be nullptr)
// start    optional canonical start positions for the template (hot start), #V x 3; it replaces
//          start_shape, and coarse_levels unless coarse_from_start
// The final objective terms (final_terms) are those of the output positions (after untangling
// and polishing). With a retry (FitOptions::min_native_dsc) progress and log_observer see the
// first run, then the rerun from iteration 0; log holds the kept run's rows.
FitResult fit_template(const geo::Mesh& initial, const FitOptions& options, const geo::Mask* mask = nullptr,
                       const geo::MatX3d* start = nullptr, const FitProgress& progress = {});

}  // namespace pm::recon
