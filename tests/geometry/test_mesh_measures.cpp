#include <doctest/doctest.h>

#include <cmath>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"

using namespace pm::geo;

namespace {

// Axis-aligned box [0, sx] x [0, sy] x [0, sz] as 12 triangles, vertex x + 2y + 4z.
Mesh box(double sx, double sy, double sz) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << sx * (i & 1), sy * ((i >> 1) & 1), sz * ((i >> 2) & 1);
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3,  // z = 0, normal -z
      4, 5, 6, 5, 7, 6,     // z = 1, +z
      0, 1, 4, 1, 5, 4,     // y = 0, -y
      2, 6, 3, 3, 6, 7,     // y = 1, +y
      0, 4, 2, 2, 4, 6,     // x = 0, -x
      1, 3, 5, 3, 7, 5;     // x = 1, +x
  return m;
}

}  // namespace

TEST_CASE("mesh_measures: box area, volume, centroid, bounding box") {
  const Mesh m = box(1.0, 2.0, 3.0);
  CHECK(total_area(m) == doctest::Approx(2 * (2.0 + 3.0 + 6.0)));
  CHECK(signed_volume(m) == doctest::Approx(6.0));
  const Eigen::Vector3d c = surface_centroid(m);
  CHECK((c - Eigen::Vector3d(0.5, 1.0, 1.5)).norm() < 1e-12);
  const BoundingBox b = bounding_box(m);
  CHECK(b.min == Eigen::Vector3d::Zero());
  CHECK(b.extent() == Eigen::Vector3d(1.0, 2.0, 3.0));
  // Every face normal is an outward axis direction.
  const MatX3d N = face_normals(m);
  for (int f = 0; f < 12; ++f) {
    const Eigen::RowVector3d mid =
        (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))) / 3.0;
    CHECK(N.row(f).norm() == doctest::Approx(1.0));
    CHECK(N.row(f).dot(mid - c.transpose()) > 0.0);
    CHECK(N.row(f).cwiseAbs().maxCoeff() == doctest::Approx(1.0));
  }
  // Reversed faces: volume changes sign, area does not.
  Mesh r = m;
  r.F.col(1).swap(r.F.col(2));
  CHECK(signed_volume(r) == doctest::Approx(-6.0));
  CHECK(total_area(r) == doctest::Approx(total_area(m)));
}

TEST_CASE("mesh_measures: volume is translation invariant for a closed mesh") {
  Mesh m = icosphere(2);
  const double v0 = signed_volume(m);
  m.V.rowwise() += Eigen::RowVector3d(10.0, -3.0, 7.0);
  CHECK(signed_volume(m) == doctest::Approx(v0).epsilon(1e-10));
  CHECK((surface_centroid(m) - Eigen::Vector3d(10.0, -3.0, 7.0)).norm() < 1e-12);
  // Far from the origin too: a 3 mm sphere 1e7 mm away (the sum about the origin cancelled to
  // -7.6e5 mm^3 there).
  Mesh small = icosphere(3);
  small.V *= 3.0;
  const double v_small = signed_volume(small);
  small.V.array() += 1e7;
  CHECK(signed_volume(small) == doctest::Approx(v_small).epsilon(1e-6));
}

TEST_CASE("mesh_measures: edge lengths of a unit cube") {
  const Mesh m = box(1.0, 1.0, 1.0);
  const Eigen::VectorXd len = edge_lengths(m);
  REQUIRE(len.size() == 18);  // 12 cube edges + 6 face diagonals
  int unit = 0, diagonal = 0;
  for (Eigen::Index e = 0; e < len.size(); ++e) {
    if (std::abs(len(e) - 1.0) < 1e-12) ++unit;
    if (std::abs(len(e) - std::sqrt(2.0)) < 1e-12) ++diagonal;
  }
  CHECK(unit == 12);
  CHECK(diagonal == 6);
  CHECK(mean_edge_length(m) == doctest::Approx((12.0 + 6.0 * std::sqrt(2.0)) / 18.0));
  CHECK(mean_edge_length(Mesh{}) == 0.0);
}

TEST_CASE("mesh_measures: vertex normals equal the normalised sum of area-weighted face normals") {
  const Mesh m = icosphere(2);
  const MatX3d N = vertex_normals(m);
  const MatX3d FN = face_normals(m);
  const Eigen::VectorXd A = face_areas(m);
  MatX3d naive = MatX3d::Zero(m.V.rows(), 3);
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) naive.row(m.F(f, k)) += A(f) * FN.row(f);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    CHECK((N.row(v) - naive.row(v).normalized()).norm() < 1e-12);
    CHECK(N.row(v).dot(m.V.row(v)) > 0.99);  // near radial on a sphere
  }
}

TEST_CASE("mesh_measures: degenerate faces and bad input") {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 1, 3;  // face 0 collinear
  const MatX3d N = face_normals(m);
  CHECK(N.row(0).norm() == 0.0);
  CHECK(N.row(1).norm() == doctest::Approx(1.0));
  CHECK(face_areas(m)(0) == 0.0);
  CHECK(vertex_normals(m).row(2).norm() == 0.0);  // only in the zero-area face
  Mesh flat = m;
  flat.F = m.F.topRows(1);
  CHECK_THROWS_AS(surface_centroid(flat), pm::InputError);
  CHECK_THROWS_AS(bounding_box(Mesh{}), pm::InputError);
  Mesh bad = m;
  bad.F(1, 2) = 4;
  CHECK_THROWS_AS(face_areas(bad), pm::InputError);
  CHECK_THROWS_AS(signed_volume(bad), pm::InputError);
  CHECK_THROWS_AS(edge_lengths(bad), pm::InputError);
}
