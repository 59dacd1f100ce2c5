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
