#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <string>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_checks.h"
#include "geometry/remesh.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;

namespace {

// The unit icosphere scaled by (a, b, c): an ellipsoid polyhedron.
Mesh ellipsoid(int level, double a, double b, double c) {
  Mesh m = icosphere(level);
  m.V = m.V * Eigen::Vector3d(a, b, c).asDiagonal();
  return m;
}

// Smallest distance from the origin to the plane of a face of the unit icosphere: every point of
// the polyhedron lies at a radius in [this, 1].
double min_face_plane_distance(const Mesh& unit) {
  double out = 1.0;
  for (Eigen::Index f = 0; f < unit.F.rows(); ++f) {
    const Eigen::Vector3d a = unit.V.row(unit.F(f, 0)), b = unit.V.row(unit.F(f, 1)), c = unit.V.row(unit.F(f, 2));
    out = std::min(out, std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  return out;
}

void check_fe_ready(const Mesh& m) {
  const MeshReport r = check_mesh(m);
  INFO(r.summary());
  CHECK(r.fe_ready());
  CHECK(r.genus == 0);
  CHECK(r.outward);
  CHECK(r.self_intersections.empty());
}

// A torus (genus 1) of n x m quads, each split in two, outward.
Mesh torus(int n, int m) {
  Mesh t;
  t.V.resize(n * m, 3);
  t.F.resize(2 * n * m, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * std::numbers::pi * i / n, v = 2 * std::numbers::pi * j / m;
      t.V.row(i * m + j) << (3 + std::cos(v)) * std::cos(u), (3 + std::cos(v)) * std::sin(u), std::sin(v);
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m, d = i * m + (j + 1) % m;
      t.F.row(2 * (i * m + j)) << a, b, c;
      t.F.row(2 * (i * m + j) + 1) << a, c, d;
    }
  return t;
}

}  // namespace

TEST_CASE("remesh: a sphere stays on itself, near-equilateral, FE-ready") {
  const Mesh unit = icosphere(4);
  Mesh sphere = unit;
  sphere.V *= 20.0;
  RemeshReport r;
  const Mesh out = remesh_isotropic(sphere, {}, &r);
  MESSAGE("sphere: " << r.vertices_before << " -> " << r.vertices_after << " vertices, min angle "
                     << r.min_angle_before_deg << " -> " << r.min_angle_after_deg << " deg, Hausdorff "
                     << r.distance_to_input << " / " << r.distance_from_input << " mm");
  // Every vertex lies on the input polyhedron, whose radius is within [20 * inner, 20].
  const double inner = 20.0 * min_face_plane_distance(unit);
  const Eigen::VectorXd radius = out.V.rowwise().norm();
  CHECK(radius.maxCoeff() <= 20.0 + 1e-9);
  CHECK(radius.minCoeff() >= inner - 1e-9);
  CHECK(20.0 - inner < 0.05);  // so "on the sphere" within 0.05 mm
  CHECK(std::abs(r.vertices_after - r.vertices_before) < 0.2 * r.vertices_before);
  CHECK(r.min_angle_after_deg > 30.0);
  CHECK(r.hausdorff() < 0.1);
  CHECK(r.min_angle_after_deg == doctest::Approx(min_triangle_angle_deg(out)));
  check_fe_ready(out);
}

TEST_CASE("remesh: a stretched ellipsoid gets min angle > 20 deg and stays on the ellipsoid") {
  const Mesh unit = icosphere(4);
  const Mesh stretched = ellipsoid(4, 40.0, 10.0, 8.0);
  RemeshReport r;
  const Mesh out = remesh_isotropic(stretched, {}, &r);
  MESSAGE("ellipsoid: " << r.vertices_before << " -> " << r.vertices_after << " vertices, L " << r.target_edge_length
                        << " mm, min angle " << r.min_angle_before_deg << " -> " << r.min_angle_after_deg
                        << " deg, Hausdorff " << r.distance_to_input << " / " << r.distance_from_input << " mm, "
                        << r.splits << " splits, " << r.collapses << " collapses, " << r.flips << " flips");
  CHECK(r.min_angle_before_deg < 15.0);
  CHECK(r.min_angle_after_deg > 20.0);
  // Mapped back by the inverse scaling, a point of the input polyhedron lies on the unit icosphere
  // polyhedron, at a radius in [inner, 1].
  const double inner = min_face_plane_distance(unit);
  const Eigen::VectorXd radius = (out.V * Eigen::Vector3d(1 / 40.0, 1 / 10.0, 1 / 8.0).asDiagonal()).rowwise().norm();
  CHECK(radius.maxCoeff() <= 1.0 + 1e-9);
  CHECK(radius.minCoeff() >= inner - 1e-9);
  // The tips (curvature radius 100/40 = 2.5 mm) are where chords cut deepest.
  CHECK(r.distance_to_input < 0.3);
  CHECK(r.distance_from_input < 0.3);
  CHECK(r.mean_distance < 0.05);
  check_fe_ready(out);

  SUBCASE("deterministic") {
    const Mesh again = remesh_isotropic(stretched);
    CHECK(again.V == out.V);
    CHECK(again.F == out.F);
  }
  SUBCASE("target edge length is honoured on average") {
    RemeshOptions o;
    o.target_edge_length = 2.0;
    const Mesh fine = remesh_isotropic(stretched, o);
    double sum = 0.0;
    for (Eigen::Index f = 0; f < fine.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) sum += (fine.V.row(fine.F(f, k)) - fine.V.row(fine.F(f, (k + 1) % 3))).norm();
    const double mean = sum / (3.0 * static_cast<double>(fine.F.rows()));
    CHECK(mean > 0.8 * 2.0);
    CHECK(mean < 1.25 * 2.0);
    check_fe_ready(fine);
  }
}

TEST_CASE("remesh: the real HRA rectum mesh (572 vertices) at L = 3 mm, FE-ready, corners pinned on request" * pm::test::needs_shared_data()) {
  const Mesh rectum = read_mesh(pm::test::shared_data("real/meshes/hra_male_rectum.stl"));
  RemeshOptions o;
  o.target_edge_length = 3.0;
  RemeshReport r;
  const Mesh out = remesh_isotropic(rectum, o, &r);
  MESSAGE("HRA rectum: " << r.vertices_before << " -> " << r.vertices_after << " vertices, min angle "
                         << r.min_angle_before_deg << " -> " << r.min_angle_after_deg << " deg, Hausdorff "
                         << r.distance_to_input << " / " << r.distance_from_input << " mm, mean " << r.mean_distance);
  CHECK(r.min_angle_after_deg > 20.0);
  CHECK(r.mean_distance < 0.1);
  check_fe_ready(out);
  // The relaxation rounds off the coarse mesh's corners; pinning the input vertices left farther
  // than 0.3 mm brings them back (fewer, worse triangles near them).
  o.feature_tolerance = 0.3;
  RemeshReport pinned;
  const Mesh kept = remesh_isotropic(rectum, o, &pinned);
  MESSAGE("HRA rectum, pinned: " << pinned.pinned << " pinned, min angle " << pinned.min_angle_after_deg
                                 << " deg, Hausdorff " << pinned.distance_to_input << " / " << pinned.distance_from_input);
  CHECK(pinned.pinned > 0);
  CHECK(pinned.distance_from_input < r.distance_from_input);
  check_fe_ready(kept);
}

TEST_CASE("remesh: bad input throws") {
  CHECK_THROWS_AS(remesh_isotropic(Mesh{}), InputError);
  Mesh m = icosphere(1);
  Mesh bad_index = m;
  bad_index.F(0, 0) = static_cast<int>(m.V.rows());
  CHECK_THROWS_AS(remesh_isotropic(bad_index), InputError);
  Mesh open = m;
  open.F = m.F.topRows(m.F.rows() - 1);
  CHECK_THROWS_AS(remesh_isotropic(open), InputError);
  Mesh flipped = m;
  std::swap(flipped.F(3, 0), flipped.F(3, 1));
  CHECK_THROWS_AS(remesh_isotropic(flipped), InputError);
  CHECK_THROWS_AS(remesh_isotropic(torus(16, 8)), InputError);
  // Two icospheres sharing one vertex: closed and edge-manifold, not vertex-manifold.
  Mesh pinched;
  pinched.V.resize(2 * m.V.rows() - 1, 3);
  pinched.V.topRows(m.V.rows()) = m.V;
  pinched.V.bottomRows(m.V.rows() - 1) = m.V.bottomRows(m.V.rows() - 1).rowwise() + Eigen::RowVector3d(2, 0, 0);
  pinched.F.resize(2 * m.F.rows(), 3);
  pinched.F.topRows(m.F.rows()) = m.F;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      pinched.F(m.F.rows() + f, k) = m.F(f, k) == 0 ? 0 : m.F(f, k) + static_cast<int>(m.V.rows()) - 1;
  CHECK_THROWS_AS(remesh_isotropic(pinched), InputError);
  RemeshOptions o;
  o.relax_step = 2.0;
  CHECK_THROWS_AS(remesh_isotropic(m, o), InputError);
  o = {};
  o.iterations = -1;
  CHECK_THROWS_AS(remesh_isotropic(m, o), InputError);
  // Zero iterations: only the final angle flips; still the same surface class.
  o = {};
  o.iterations = 0;
  check_fe_ready(remesh_isotropic(m, o));
}
