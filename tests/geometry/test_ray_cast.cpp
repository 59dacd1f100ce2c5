#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/ray_cast.h"

using namespace pm;

namespace {

// Every triangle tested: the reference the grid must reproduce (the same crossing; the last bits
// may differ where the compiler fuses the arithmetic differently).
double brute_force(const geo::Mesh& m, const Eigen::Vector3d& o, const Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = direction.normalized();
  double best = -1;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
    const double det = e1.dot(p);
    if (det == 0.0) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(q) / det;
    if (t > 0.0) best = std::max(best, t);
  }
  return best;
}

geo::MatX3d random_directions(int n, Rng& rng) {
  geo::MatX3d d(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) d(i, k) = rng.normal();
  return d;
}

}  // namespace

TEST_CASE("last_crossings: a sphere's radius from its centre, in every direction") {
  const geo::Mesh s = geo::icosphere(4);
  Rng rng(3);
  const geo::MatX3d d = random_directions(500, rng);
  const std::vector<double> t = geo::last_crossings(s, Eigen::Vector3d::Zero(), d);
  for (double x : t) {
    CHECK(x > 0.99);  // the inscribed polyhedron lies within 0.5 % of the unit sphere at level 4
    CHECK(x <= 1.0 + 1e-12);
  }
}

TEST_CASE("last_crossings: equals the test against every triangle on a bumpy surface, from inside and outside") {
  geo::Mesh s = geo::icosphere(3);
  Rng rng(5);
  for (Eigen::Index i = 0; i < s.V.rows(); ++i) {
    const Eigen::Vector3d p = s.V.row(i);
    // Lobes make rays cross the surface several times: the last crossing is not the first.
    const double r = 1.0 + 0.45 * std::sin(5 * p.x()) * std::cos(4 * p.y()) + 0.05 * rng.uniform();
    s.V.row(i) = (r * p).transpose();
  }
  s.V.col(0) *= 3.0;  // stretched, so the grid's cells are not cubes of the box
  const geo::MatX3d d = random_directions(400, rng);
  for (const Eigen::Vector3d& origin : {Eigen::Vector3d(0.1, -0.2, 0.05), Eigen::Vector3d(4.5, 0.3, -0.2), Eigen::Vector3d(0, 0, 0)}) {
    const std::vector<double> t = geo::last_crossings(s, origin, d);
    int hits = 0, misses = 0;
    for (Eigen::Index r = 0; r < d.rows(); ++r) {
      const double expected = brute_force(s, origin, d.row(r).transpose());
      if (expected < 0) CHECK(t[static_cast<std::size_t>(r)] == -1.0);
      else CHECK(t[static_cast<std::size_t>(r)] == doctest::Approx(expected).epsilon(1e-12));
      (t[static_cast<std::size_t>(r)] > 0 ? hits : misses) += 1;
    }
    CHECK(hits > 0);
    if (origin.x() > 4) CHECK(misses > 0);  // from outside, rays away from the surface miss it
    else CHECK(misses == 0);               // from inside, every ray leaves the closed surface
  }
}

TEST_CASE("last_crossings: axis-aligned rays and rays along cell faces") {
  const geo::Mesh s = geo::icosphere(2);
  geo::MatX3d d(6, 3);
  d << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  const std::vector<double> t = geo::last_crossings(s, Eigen::Vector3d::Zero(), d);
  for (Eigen::Index r = 0; r < 6; ++r)
    CHECK(t[static_cast<std::size_t>(r)] == doctest::Approx(brute_force(s, Eigen::Vector3d::Zero(), d.row(r).transpose())).epsilon(1e-12));
  for (double x : t) CHECK(x > 0.9);
}

TEST_CASE("last_crossings: bad input is refused") {
  const geo::Mesh s = geo::icosphere(1);
  geo::MatX3d zero = geo::MatX3d::Zero(1, 3);
  CHECK_THROWS_AS(geo::last_crossings(s, Eigen::Vector3d::Zero(), zero), InputError);
  geo::MatX3d nan(1, 3);
  nan << std::nan(""), 0, 1;
  CHECK_THROWS_AS(geo::last_crossings(s, Eigen::Vector3d::Zero(), nan), InputError);
  CHECK_THROWS_AS(geo::last_crossings(geo::Mesh{}, Eigen::Vector3d::Zero(), geo::MatX3d::Ones(1, 3)), InputError);
  CHECK(geo::last_crossings(s, Eigen::Vector3d::Zero(), geo::MatX3d(0, 3)).empty());
}
