#include "recon/evaluate/measure.h"

#include <algorithm>
#include <chrono>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/mesh_checks.h"
#include "geometry/metrics.h"
#include "recon/tetra/tet_quality.h"

namespace pm::eval {

namespace {

// Independent streams per measurement, so that a row does not depend on what was measured before.
enum Stream : std::uint64_t { chamfer_stream = 1, distance_stream = 2, curve_stream = 3 };

Rng stream(std::uint64_t seed, Stream s) { return Rng(seed * 0x9E3779B97F4A7C15ULL + s); }

}  // namespace

Reference make_reference(const geo::Mesh* truth, const geo::Mesh& marching_cubes, const geo::Mask& mask) {
  Reference ref;
  ref.truth = truth;
  ref.frame = geo::CanonicalFrame::of(truth ? truth->V : marching_cubes.V);
  ref.mask = &mask;
  return ref;
}

void measure_surface(const geo::Mesh& mesh, const Reference& ref, const geo::MatX3d* ls_before,
                     const MeasureOptions& options, OrganResult& r) {
  const geo::Mesh canonical{ref.frame.to_canonical(mesh.V), mesh.F};
  if (ref.truth) {
    const geo::Mesh truth_canonical{ref.frame.to_canonical(ref.truth->V), ref.truth->F};
    Rng rng = stream(options.seed, chamfer_stream);
    r[Metric::cd] = geo::chamfer_distance(canonical, truth_canonical, options.cd_samples, rng);
    // Chamfer is quadratic in the scale: the same samples in mm.
    r[Metric::cd_mm2] = r[Metric::cd] / (ref.frame.scale * ref.frame.scale);
    r[Metric::dsc64] = geo::dice_on_grid(mesh, *ref.truth, options.dsc_grid);
    Rng drng = stream(options.seed, distance_stream);
    const geo::SurfaceDistances d = geo::surface_distances(mesh, *ref.truth, options.distance_samples, drng);
    r[Metric::mean_distance] = d.mean_symmetric;
    r[Metric::hd95] = d.hd95;
  }
  r[Metric::nc] = geo::normal_consistency(mesh);
  r[Metric::elc] = geo::edge_length_consistency(canonical);
  if (ls_before) r[Metric::ls] = geo::laplacian_smoothing(*ls_before, canonical.V, mesh.F);
  if (ref.mask) r[Metric::native_dsc] = geo::dice_against_mask(mesh, *ref.mask);
  const geo::MeshReport report = geo::check_mesh(mesh);
  r[Metric::self_intersecting_faces] = geo::self_intersecting_face_percent(report.self_intersections, static_cast<int>(mesh.F.rows()));
  r[Metric::fe_ready] = report.fe_ready() ? 1 : 0;
  r[Metric::vertices] = static_cast<double>(mesh.V.rows());
}

CurvePoint measure_curve_point(int iteration, const geo::Mesh& mesh, const Reference& ref, const MeasureOptions& options) {
  CurvePoint p;
  p.iteration = iteration;
  if (!ref.truth) return p;
  p.dsc64 = geo::dice_on_grid(mesh, *ref.truth, options.dsc_grid);
  Rng rng = stream(options.seed, curve_stream);
  p.mean_distance = geo::surface_distances(mesh, *ref.truth, options.curve_samples, rng).mean_symmetric;
  return p;
}

const char* tet_settings_name(TetSettings settings) {
  return settings == TetSettings::paper ? "paper" : "pipeline";
}

tetra::TetraOptions tetra_options(TetSettings settings, const geo::Mesh& surface) {
  tetra::TetraOptions o;
  o.algorithm = tetra::TetAlgorithm::delaunay;
  o.max_delaunay_iterations = static_cast<int>(std::min<Eigen::Index>(100'000'000, std::max<Eigen::Index>(10'000, 10 * surface.V.rows())));
  if (settings == TetSettings::paper) {
    o.prepare_surfaces = false;
    o.improve = false;  // Gmsh's own optimiser then runs (tet_mesh.h)
  }
  return o;
}

void measure_tets(const geo::Mesh& mesh, TetSettings settings, OrganResult& r) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const tetra::TetMesh tets = tetra::tetrahedralize({mesh}, tetra_options(settings, mesh));
    const tetra::QualityReport q = tetra::quality_report(tets);
    r[Metric::tets] = q.num_tets;
    r[Metric::tets_inverted] = q.inverted;
    r[Metric::sicn_min] = q.sicn.min;
    r[Metric::sicn_worst10] = q.sicn.mean_worst10;
    r[Metric::sige_min] = q.sige.min;
    r[Metric::sige_worst10] = q.sige.mean_worst10;
    r[Metric::gamma_min] = q.gamma.min;
    r[Metric::gamma_worst10] = q.gamma.mean_worst10;
  } catch (const InputError& e) {
    r.tet_error = e.what();
  }
  r[Metric::tet_seconds] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace pm::eval
