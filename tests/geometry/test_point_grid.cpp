#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/point_grid.h"

using namespace pm;
using namespace pm::geo;

namespace {

template <class T>
typename PointGrid<T>::Points random_sphere_points(int n, Rng& rng, double radius = 1.0) {
  typename PointGrid<T>::Points p(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
    p.row(i) = (radius * v.normalized()).cast<T>().transpose();
  }
  return p;
}

// Brute force with the same tie rule (lowest index among equal distances).
template <class T>
std::pair<int, double> brute(const typename PointGrid<T>::Points& p, const Eigen::Matrix<T, 1, 3>& q) {
  int best = -1;
  double d_best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.rows(); ++i) {
    const double d = (p.row(i).template cast<double>() - q.template cast<double>()).squaredNorm();
    if (d < d_best) d_best = d, best = i;
  }
  return {best, d_best};
}

}  // namespace

TEST_CASE("point grid: exact nearest neighbours against brute force (surface, volume, outside queries)") {
  Rng rng(3);
  const auto pts = random_sphere_points<double>(3000, rng);
  PointGrid<double> grid(pts);
  PointGrid<double>::Points queries(2000, 3);
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
    const double r = i < 1000 ? rng.uniform(0.9, 1.1) : rng.uniform(0.0, 4.0);  // near the surface, and anywhere
    queries.row(i) = (r * v.normalized()).transpose();
  }
  std::vector<int> idx;
  std::vector<double> sq;
  grid.nearest_all(queries, idx, sq);
  for (int i = 0; i < 2000; ++i) {
    const auto [b, d] = brute<double>(pts, queries.row(i));
    CHECK(idx[i] == b);
    CHECK(sq[i] == d);
  }
  // Volume points and very clustered points also work (the grid is exact for any spacing).
  PointGrid<float>::Points blob(500, 3);
  for (int i = 0; i < 500; ++i)
    blob.row(i) = Eigen::RowVector3f(static_cast<float>(rng.uniform(0, 0.01)), static_cast<float>(rng.uniform(0, 10)),
                                     static_cast<float>(i < 250 ? 0.0 : rng.uniform(-5, 5)));
  PointGrid<float> g2(blob);
  for (int i = 0; i < 300; ++i) {
    Eigen::RowVector3f q(static_cast<float>(rng.uniform(-3, 3)), static_cast<float>(rng.uniform(-3, 13)),
                         static_cast<float>(rng.uniform(-8, 8)));
    const auto hit = g2.nearest(q);
    CHECK(hit.index == brute<float>(blob, q).first);
  }
}

TEST_CASE("point grid: ties go to the lowest index; degenerate sets; bad input") {
  PointGrid<double>::Points dup(4, 3);
  dup << 1, 1, 1, 0, 0, 0, 1, 1, 1, 0, 0, 0;
  PointGrid<double> grid(dup);
  CHECK(grid.nearest(Eigen::RowVector3d(0.1, 0, 0)).index == 1);
  CHECK(grid.nearest(Eigen::RowVector3d(0.9, 1, 1)).index == 0);
  PointGrid<double>::Points one(1, 3);
  one << 5, 5, 5;
  CHECK(PointGrid<double>(one).nearest(Eigen::RowVector3d(-100, 3, 2)).index == 0);
  CHECK_THROWS_AS(PointGrid<double>{PointGrid<double>::Points(0, 3)}, InputError);
  PointGrid<double>::Points nan(1, 3);
  nan << std::nan(""), 0, 0;
  CHECK_THROWS_AS(PointGrid<double>{nan}, InputError);
}

TEST_CASE("point grid: far queries (a cold start) and queries far outside the box stay exact") {
  Rng rng(5);
  // The target: a small ellipsoid shell; the queries: a sphere of radius 1 around it, its centre,
  // and points far outside the grid's box.
  PointGrid<float>::Points pts = random_sphere_points<float>(5000, rng);
  pts.col(0) *= 0.3f;
  pts.col(2) *= 0.5f;
  const PointGrid<float> grid(pts);
  PointGrid<float>::Points queries = random_sphere_points<float>(1500, rng);
  queries.row(0).setZero();
  queries.row(1) << 40.0f, -3.0f, 2.0f;
  queries.row(2) << -1e6f, 1e6f, 0.5f;
  std::vector<int> idx;
  std::vector<float> sq;
  grid.nearest_all(queries, idx, sq);
  for (int i = 0; i < queries.rows(); ++i) {
    const auto [b, d] = brute<float>(pts, queries.row(i));
    CHECK(idx[i] == b);
    CHECK(sq[i] == static_cast<float>(d));
    CHECK(grid.nearest(queries.row(i)).index == idx[i]);
  }
}

TEST_CASE("point grid: exact ties across cell boundaries go to the lowest index") {
  // A lattice: queries at the centres of lattice cubes are equidistant from 8 points that the
  // grid files in different cells; the lowest original row must win whatever the cell order.
  const int m = 12;
  PointGrid<double>::Points lattice(m * m * m, 3);
  std::vector<int> shuffled(static_cast<std::size_t>(m * m * m));
  for (int i = 0; i < m * m * m; ++i) shuffled[static_cast<std::size_t>(i)] = (i * 7919) % (m * m * m);  // a permutation
  for (int i = 0; i < m * m * m; ++i) {
    const int p = shuffled[static_cast<std::size_t>(i)];
    lattice.row(i) << p % m, (p / m) % m, p / (m * m);
  }
  for (double cell : {0.0, 0.5, 1.0, 2.5}) {
    const PointGrid<double> grid(lattice, cell);
    PointGrid<double>::Points queries(200, 3);
    Rng rng(9);
    for (int i = 0; i < 200; ++i)
      queries.row(i) << std::floor(rng.uniform(-2, m + 1)) + 0.5, std::floor(rng.uniform(0, m - 1)) + 0.5,
          i % 2 ? std::floor(rng.uniform(0, m - 1)) + 0.5 : std::floor(rng.uniform(0, m));
    std::vector<int> idx;
    std::vector<double> sq;
    grid.nearest_all(queries, idx, sq);
    for (int i = 0; i < 200; ++i) {
      const auto [b, d] = brute<double>(lattice, queries.row(i));
      CHECK(idx[i] == b);
      CHECK(sq[i] == d);
    }
  }
  PointGrid<double>::Points bad(1, 3);
  bad << 0, std::numeric_limits<double>::infinity(), 0;
  std::vector<int> idx;
  std::vector<double> sq;
  CHECK_THROWS_AS(PointGrid<double>(lattice).nearest_all(bad, idx, sq), InputError);
}
