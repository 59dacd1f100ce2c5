#include <doctest/doctest.h>

#include <limits>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/surface_distance.h"

using namespace pm;
using namespace pm::geo;

namespace {

// A closed octahedron-like random surface: a few triangles, random positions.
Mesh random_triangles(int faces, Rng& rng) {
  Mesh m;
  m.V.resize(3 * faces, 3);
  m.F.resize(faces, 3);
  for (int f = 0; f < faces; ++f) {
    const Eigen::RowVector3d c(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    for (int k = 0; k < 3; ++k) {
      m.V.row(3 * f + k) = c + Eigen::RowVector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      m.F(f, k) = 3 * f + k;
    }
  }
  return m;
}

}  // namespace

TEST_CASE("closest point on a triangle: regions, degenerate triangles, and a sampled minimum") {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  CHECK((closest_point_on_triangle({0.2, 0.2, 3}, a, b, c) - Eigen::Vector3d(0.2, 0.2, 0)).norm() < 1e-15);
  CHECK((closest_point_on_triangle({-1, -1, 0}, a, b, c) - a).norm() < 1e-15);
  CHECK((closest_point_on_triangle({2, -1, 0}, a, b, c) - b).norm() < 1e-15);
  CHECK((closest_point_on_triangle({1, 1, 0}, a, b, c) - Eigen::Vector3d(0.5, 0.5, 0)).norm() < 1e-15);
  CHECK((closest_point_on_triangle({0.5, -2, 1}, a, b, c) - Eigen::Vector3d(0.5, 0, 0)).norm() < 1e-15);
  // Collinear triangle: the closest point of its segments.
  CHECK((closest_point_on_triangle({0.5, 1, 0}, a, b, Eigen::Vector3d(2, 0, 0)) - Eigen::Vector3d(0.5, 0, 0)).norm() <
        1e-15);
  // No sampled point of the triangle is closer than the returned one.
  Rng rng(4);
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d p(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double d = (closest_point_on_triangle(p, a, b, c) - p).norm();
    for (int s = 0; s < 50; ++s) {
      double u = rng.uniform(), v = rng.uniform();
      if (u + v > 1) u = 1 - u, v = 1 - v;
      CHECK(d <= (a + u * (b - a) + v * (c - a) - p).norm() + 1e-12);
    }
  }
}

TEST_CASE("BVH point-to-surface distance equals the brute-force minimum over faces") {
  Rng rng(5);
  const Mesh m = random_triangles(300, rng);
  SurfaceDistance sd(m.V, m.F);
  MatX3d q(500, 3);
  for (int i = 0; i < 500; ++i) q.row(i) = Eigen::RowVector3d(rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-8, 8));
  const Eigen::VectorXd d = sd.distances(q);
  for (int i = 0; i < 500; ++i) {
    double best = std::numeric_limits<double>::infinity();
    int best_face = -1;
    for (int f = 0; f < m.F.rows(); ++f) {
      const double df = (closest_point_on_triangle(q.row(i).transpose(), m.V.row(m.F(f, 0)).transpose(),
                                                   m.V.row(m.F(f, 1)).transpose(), m.V.row(m.F(f, 2)).transpose()) -
                         q.row(i).transpose())
                            .squaredNorm();
      if (df < best) best = df, best_face = f;
    }
    CHECK(d[i] == doctest::Approx(std::sqrt(best)).epsilon(1e-12));
    CHECK(sd.closest(q.row(i).transpose()).face == best_face);
  }
  CHECK_THROWS_AS(SurfaceDistance(m.V, MatX3i(0, 3)), InputError);
}
