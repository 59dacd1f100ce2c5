// Surface preparation and tet improvement (surface_prep.h, tet_improve.h).
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/tetra/surface_prep.h"
#include "recon/tetra/tet_improve.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"
#include "tests/support/sagittal.h"
#include "tests/support/sanitizers.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::tetra;

namespace {

double volume_sum(const TetMesh& m) {
  double v = 0;
  for (Eigen::Index t = 0; t < m.T.rows(); ++t) {
    Eigen::Matrix3d J;
    for (int k = 0; k < 3; ++k) J.col(k) = (m.V.row(m.T(t, k + 1)) - m.V.row(m.T(t, 0))).transpose();
    v += J.determinant() / 6.0;
  }
  return v;
}

// Faces of exactly one tet, each sorted, the list sorted (a naive reference).
std::vector<std::array<int, 3>> boundary_faces(const TetMesh& m) {
  std::vector<std::array<int, 3>> all;
  for (Eigen::Index t = 0; t < m.T.rows(); ++t)
    for (int skip = 0; skip < 4; ++skip) {
      std::array<int, 3> f;
      int n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != skip) f[n++] = m.T(t, k);
      std::sort(f.begin(), f.end());
      all.push_back(f);
    }
  std::sort(all.begin(), all.end());
  std::vector<std::array<int, 3>> out;
  for (std::size_t i = 0; i < all.size(); ++i)
    if ((i == 0 || all[i - 1] != all[i]) && (i + 1 == all.size() || all[i + 1] != all[i])) out.push_back(all[i]);
  return out;
}

// Octahedron (+-x, +-y, +-z) around an interior node at `centre`: 8 tets.
TetMesh octahedron(const Eigen::Vector3d& centre) {
  TetMesh m;
  m.V.resize(7, 3);
  m.V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, centre.x(), centre.y(), centre.z();
  m.T.resize(8, 4);
  int t = 0;
  for (int x : {0, 1})
    for (int y : {2, 3})
      for (int z : {4, 5}) {
        m.T.row(t) << x, y, z, 6;
        Eigen::Matrix3d J;
        for (int k = 0; k < 3; ++k) J.col(k) = (m.V.row(m.T(t, k + 1)) - m.V.row(m.T(t, 0))).transpose();
        if (J.determinant() < 0) std::swap(m.T(t, 1), m.T(t, 2));
        ++t;
      }
  m.region.assign(8, 0);
  return m;
}

}  // namespace

TEST_CASE("improve_tets: smoothing moves the interior node back, boundary fixed, volume kept") {
  TetMesh m = octahedron({0.35, -0.25, 0.2});
  const geo::MatX3d before = m.V;
  const double q0 = quality_report(m).sicn.min;
  const double v0 = volume_sum(m);
  TetImproveOptions o;
  o.insert_nodes = false;
  const TetImproveStats s = improve_tets(m, o);
  const QualityReport r = quality_report(m);
  CHECK(s.sicn_min_before == doctest::Approx(q0));
  CHECK(s.sicn_min_after == doctest::Approx(r.sicn.min));
  CHECK(r.sicn.min > q0 + 0.2);
  CHECK(r.inverted == 0);
  CHECK(m.V.topRows(6) == before.topRows(6));
  CHECK(m.V.row(6).norm() < 0.1);  // the optimum is the centre
  CHECK(volume_sum(m) == doctest::Approx(v0).epsilon(1e-12));
}

TEST_CASE("improve_tets: 3-2 edge removal of a long interior edge") {
  // Ring triangle at z = 0, edge ends at z = +-1.4: three needles around a long edge; the two
  // tets over the triangle are near regular.
  TetMesh m;
  m.V.resize(5, 3);
  m.V << 1, 0, 0, -0.5, std::sqrt(3.0) / 2, 0, -0.5, -std::sqrt(3.0) / 2, 0, 0, 0, -1.4, 0, 0, 1.4;
  m.T.resize(3, 4);
  for (int i = 0; i < 3; ++i) m.T.row(i) << 3, 4, i, (i + 1) % 3;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix3d J;
    for (int k = 0; k < 3; ++k) J.col(k) = (m.V.row(m.T(i, k + 1)) - m.V.row(m.T(i, 0))).transpose();
    REQUIRE(J.determinant() > 0);
  }
  m.region.assign(3, 0);
  const auto faces = boundary_faces(m);
  const double q0 = quality_report(m).sicn.min, v0 = volume_sum(m);
  const TetImproveStats s = improve_tets(m);
  CHECK(s.edge_removals == 1);
  CHECK(m.T.rows() == 2);
  CHECK(quality_report(m).sicn.min > q0);
  CHECK(quality_report(m).inverted == 0);
  CHECK(boundary_faces(m) == faces);
  CHECK(volume_sum(m) == doctest::Approx(v0).epsilon(1e-12));
}

TEST_CASE("improve_tets: a Gmsh sphere mesh gets better, same boundary, same volume, deterministic") {
  geo::Mesh sphere = geo::icosphere(3);
  sphere.V *= 10.0;
  TetraOptions off;
  off.prepare_surfaces = false;
  off.improve = false;
  const TetMesh gmsh = tetrahedralize({sphere}, off);
  TetMesh a = gmsh, b = gmsh;
  const TetImproveStats s = improve_tets(a);
  improve_tets(b);
  const QualityReport before = quality_report(gmsh), after = quality_report(a);
  MESSAGE("sphere level 3: SICN min " << before.sicn.min << " -> " << after.sicn.min << ", worst10 "
                                      << before.sicn.mean_worst10 << " -> " << after.sicn.mean_worst10 << "; "
                                      << s.edge_removals << " edge removals, " << s.flips_23 << " 2-3 flips, "
                                      << s.nodes_moved << " moves, " << s.nodes_inserted << " insertions");
  CHECK(after.inverted == 0);
  CHECK(after.sicn.min >= before.sicn.min);
  CHECK(after.sicn.mean_worst10 > before.sicn.mean_worst10);
  CHECK(boundary_faces(a) == boundary_faces(gmsh));
  CHECK(volume_sum(a) == doctest::Approx(volume_sum(gmsh)).epsilon(1e-9));
  CHECK(a.V.topRows(sphere.V.rows()) == gmsh.V.topRows(sphere.V.rows()));
  CHECK(a.T == b.T);
  CHECK(a.V == b.V);

  TetMesh bad = gmsh;
  bad.T(0, 0) = static_cast<int>(bad.V.rows());
  CHECK_THROWS_AS(improve_tets(bad), InputError);
}

TEST_CASE("prepare_surface: real HRA bladder, better triangles, FE-ready, shape kept (remesh and relax)" * pm::test::needs_shared_data()) {
  const geo::Mesh bladder = geo::read_mesh(pm::test::shared_data("real/meshes/hra_male_bladder.stl"));
  for (const SurfacePrepMethod method : {SurfacePrepMethod::remesh, SurfacePrepMethod::relax}) {
    SurfacePrepOptions o;
    o.method = method;
    SurfacePrepReport r;
    const geo::Mesh out = prepare_surface(bladder, o, &r);
    const geo::Mesh again = prepare_surface(bladder, o);
    MESSAGE("bladder surface (" << std::string(to_string(method)) << "): " << r.vertices_before << " -> " << r.vertices_after
                                << " vertices, min angle " << r.min_angle_before_deg << " -> " << r.min_angle_after_deg
                                << " deg, " << r.flips << " flips, Hausdorff " << r.distance_to_input << " / "
                                << r.distance_from_input << " mm, volume " << 100 * r.volume_change << " %");
    CHECK_FALSE(r.reverted);
    CHECK(r.method == method);
    CHECK(r.min_angle_after_deg > r.min_angle_before_deg);
    CHECK(r.min_angle_before_deg == doctest::Approx(geo::min_triangle_angle_deg(bladder)));
    CHECK(geo::check_mesh(out).fe_ready());
    CHECK(r.vertices_after == out.V.rows());
    if (method == SurfacePrepMethod::relax) CHECK(out.V.rows() == bladder.V.rows());
    CHECK(std::abs(r.volume_change) < 0.01);
    CHECK(r.hausdorff <= o.max_hausdorff);
    CHECK(r.mean_distance < 0.1);
    CHECK(r.hausdorff == doctest::Approx(std::max(geo::sampled_distance(out, bladder).max, geo::sampled_distance(bladder, out).max)));
    CHECK(out.V == again.V);
    CHECK(out.F == again.F);
  }
  // A tolerance the preparation cannot meet keeps the input.
  SurfacePrepOptions tight;
  tight.max_hausdorff = 1e-6;
  SurfacePrepReport r;
  const geo::Mesh kept = prepare_surface(bladder, tight, &r);
  CHECK(r.reverted);
  CHECK(kept.V == bladder.V);
  CHECK(kept.F == bladder.F);
  CHECK_THROWS_AS(prepare_surface(geo::Mesh{}), InputError);
  tight.max_hausdorff = 0.0;
  CHECK_THROWS_AS(prepare_surface(bladder, tight), InputError);
}

TEST_CASE("tetrahedralize: both stages raise the real bladder's worst elements; switching them off" * pm::test::needs_shared_data()) {
  const geo::Mesh bladder = geo::read_mesh(pm::test::shared_data("real/meshes/hra_male_bladder.stl"));
  TetraOptions off;
  off.prepare_surfaces = false;
  off.improve = false;
  TetraLog log;
  const QualityReport plain = quality_report(tetrahedralize({bladder}, off, &log));
  CHECK(log.surfaces.empty());
  CHECK(log.improve.rounds == 0);
  const TetMesh on_mesh = tetrahedralize({bladder}, {}, &log);
  const QualityReport on = quality_report(on_mesh);
  MESSAGE("HRA bladder: SICN min " << plain.sicn.min << " -> " << on.sicn.min << ", worst10 " << plain.sicn.mean_worst10
                                   << " -> " << on.sicn.mean_worst10 << "; prep " << log.seconds_prep << " s, gmsh "
                                   << log.seconds_gmsh << " s, improve " << log.seconds_improve << " s");
  REQUIRE(log.surfaces.size() == 1);
  CHECK(log.improve.rounds > 0);
  CHECK(on.inverted == 0);
  CHECK(on.sicn.min > plain.sicn.min);
  CHECK(on.sicn.mean_worst10 > plain.sicn.mean_worst10);
  CHECK(on.sicn.min >= 0.35);  // measured 0.476 (0.009 without the two stages)
  CHECK(on.sicn.mean_worst10 >= 0.45);  // measured 0.498
  CHECK(volume_sum(on_mesh) == doctest::Approx(geo::signed_volume(bladder)).epsilon(0.01));
}


TEST_CASE("issue #6 acceptance on the cold-start fit of the real HRA rectum (stretched triangles)" * pm::test::needs_shared_data() *
          pm::test::not_under_sanitizers()) {
  // The atlas rectum as a sagittal MRI mask, fitted from the sphere with the default options (as
  // `pelvimesh fit`), then `pelvimesh tetra`'s defaults.
  const geo::Mesh truth = geo::read_mesh(pm::test::shared_data("real/meshes/hra_male_rectum.stl"));
  const geo::Mask mask = test::sagittal_mask(truth);
  recon::InitialSurfaceOptions target_options;
  target_options.method = recon::default_fit_target;
  const recon::InitialSurface target = recon::initial_surface(mask, "rectum", target_options);
  const geo::Mesh fit = recon::fit_template(target.mesh, recon::FitOptions{}, &target.mask).mesh;
  TetraLog log;
  const TetMesh mesh = tetrahedralize({fit}, {}, &log);
  const QualityReport q = quality_report(mesh);
  REQUIRE(log.surfaces.size() == 1);
  const SurfacePrepReport& prep = log.surfaces[0];
  MESSAGE("HRA rectum fit: surface min angle " << prep.min_angle_before_deg << " -> " << prep.min_angle_after_deg
                                               << " deg, Hausdorff " << prep.hausdorff << " mm (mean "
                                               << prep.mean_distance << "); SICN min " << q.sicn.min << ", worst10 "
                                               << q.sicn.mean_worst10 << ", " << q.inverted << " inverted; prep "
                                               << log.seconds_prep << " s, gmsh " << log.seconds_gmsh << " s, improve "
                                               << log.seconds_improve << " s");
  CHECK_FALSE(prep.reverted);
  CHECK(prep.min_angle_before_deg < 10.0);  // the case this is about
  CHECK(prep.min_angle_after_deg > 20.0);
  CHECK(prep.mean_distance < 0.15);
  CHECK(q.inverted == 0);
  CHECK(q.sicn.min >= 0.3);
  CHECK(q.sicn.mean_worst10 >= 0.45);
  CHECK(volume_sum(mesh) == doctest::Approx(geo::signed_volume(fit)).epsilon(0.02));
}
