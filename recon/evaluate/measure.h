// The measures of one reconstructed surface (METHOD.md §5, geometry/metrics.h: one implementation
// each, called here) and of its tetrahedral mesh (paper Table 3), written into an OrganResult.
#pragma once

#include <cstdint>

#include "geometry/canonical.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "recon/evaluate/result.h"
#include "recon/tetra/tet_mesh.h"

namespace pm::eval {

struct MeasureOptions {
  int cd_samples = 5000;        // per surface (eq. 8, the paper's 5000)
  int distance_samples = 5000;  // per surface, for the mean distance and HD95
  int curve_samples = 2000;     // per surface, for the distance of the convergence curves
  int dsc_grid = 64;            // the paper's 64^3
  std::uint64_t seed = 0;       // every measurement draws from its own Rng(seed)
};

// What a reconstruction of one organ is judged against.
//   truth  the true surface in world mm (nullptr: unknown; the truth measures stay NaN)
//   frame  canonical frame of the truth, else of the organ's marching-cubes surface
//   mask   the cleaned organ mask (native DSC)
struct Reference {
  const geo::Mesh* truth = nullptr;
  geo::CanonicalFrame frame;
  const geo::Mask* mask = nullptr;
};
Reference make_reference(const geo::Mesh* truth, const geo::Mesh& marching_cubes, const geo::Mask& mask);

// Fills cd, cd_mm2, dsc64, mean_distance, hd95 (when the truth is known), nc, elc, native_dsc,
// self_intersecting_faces, fe_ready, vertices, and ls when `ls_before` is given: #V x 3 positions
// of the same connectivity before the deformation, canonical (the template icosphere, or a
// smoother's input mapped into ref.frame).
void measure_surface(const geo::Mesh& mesh, const Reference& ref, const geo::MatX3d* ls_before,
                     const MeasureOptions& options, OrganResult& result);

// DSC (64^3) and mean distance to the truth of one intermediate surface (Fig. 6); NaN without truth.
CurvePoint measure_curve_point(int iteration, const geo::Mesh& mesh, const Reference& ref, const MeasureOptions& options);

// The tetrahedral meshing of every method's surface, with the same settings for all:
//   paper     Gmsh Delaunay on the surface as given, Gmsh's own optimiser (the paper's Table 3)
//   pipeline  pelvimesh tetra's defaults: isotropic surface remeshing first, our tet improvement
// Both cap Gmsh's Delaunay refinement at max(10^4, 10 x the surface's vertices) iterations
// (gmsh_session.h: without a cap Gmsh 4.8.4 never finished on some Laplacian-smoothed
// marching-cubes surfaces; a converging refinement needs about one iteration per point).
enum class TetSettings { paper, pipeline };
const char* tet_settings_name(TetSettings settings);
tetra::TetraOptions tetra_options(TetSettings settings, const geo::Mesh& surface);

// Fills tets, tets_inverted, the lowest SICN / SIGE / gamma and the means of their 10 worst, and
// tet_seconds; on a failure (a surface Gmsh cannot mesh: self-intersecting, open) sets tet_error.
void measure_tets(const geo::Mesh& mesh, TetSettings settings, OrganResult& result);

}  // namespace pm::eval
