#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <utility>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "common/rng.h"
#include "geometry/kdtree.h"

using namespace pm;
using namespace pm::geo;

namespace {

// Random points in the unit cube; every 7th point is an exact copy of an earlier one, so ties
// (equal distances at different indices) occur.
template <class Points>
Points random_points(int n, std::uint64_t seed) {
  Rng rng(seed);
  Points P(n, 3);
  for (int i = 0; i < n; ++i) {
    if (i > 10 && i % 7 == 0) {
      P.row(i) = P.row(static_cast<int>(rng.below(static_cast<std::uint64_t>(i))));
    } else {
      for (int d = 0; d < 3; ++d) P(i, d) = static_cast<typename Points::Scalar>(rng.uniform());
    }
  }
  return P;
}

template <class Points>
typename Points::Scalar sqdist(const Points& P, int i, const Points& Q, int q) {
  typename Points::Scalar r = 0;
  for (int d = 0; d < 3; ++d) {
    const auto diff = Q(q, d) - P(i, d);
    r += diff * diff;
  }
  return r;
}

// Brute force: all points sorted by (squared distance, index).
template <class Points>
std::vector<int> brute_order(const Points& P, const Points& Q, int q) {
  std::vector<int> order(static_cast<std::size_t>(P.rows()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sqdist(P, a, Q, q) < sqdist(P, b, Q, q); });
  return order;
}

template <class Scalar>
void check_against_brute_force() {
  using Tree = KdTreeT<Scalar>;
  using Points = typename Tree::Points;
  const Points P = random_points<Points>(1500, 1);
  // Queries: fresh random points, and every 5th tree point itself (exact hits, duplicate ties).
  Points Q = random_points<Points>(300, 2);
  for (int q = 0; q < Q.rows(); q += 5) Q.row(q) = P.row((q * 37) % P.rows());
  const Tree tree(P);
  const int k = 9;
  const auto all = tree.nearest_all(Q);
  const auto all_k = tree.knn_all(Q, k);
  int ties_seen = 0;
  for (int q = 0; q < Q.rows(); ++q) {
    const std::vector<int> order = brute_order(P, Q, q);
    const auto nn = tree.nearest(Q.row(q));
    CHECK(nn.index == order[0]);
    CHECK(nn.sqdist == sqdist(P, order[0], Q, q));
    CHECK(all.index(q) == order[0]);
    CHECK(all.sqdist(q) == nn.sqdist);
    const auto kn = tree.knn(Q.row(q), k);
    for (int j = 0; j < k; ++j) {
      CHECK(kn.index(j) == order[j]);
      CHECK(kn.sqdist(j) == sqdist(P, order[j], Q, q));
      CHECK(all_k.index(q, j) == order[j]);
      if (j > 0 && kn.sqdist(j) == kn.sqdist(j - 1)) ++ties_seen;
    }
  }
  CHECK(ties_seen > 10);  // the tie-breaking rule was exercised
}

}  // namespace

TEST_CASE("KdTree 1-NN and k-NN equal brute force, ties to the lowest index (double and float)") {
  check_against_brute_force<double>();
  check_against_brute_force<float>();
}

TEST_CASE("KdTree batch queries are thread-count independent; rebuild follows moved points") {
  MatX3d P = random_points<MatX3d>(4000, 3);
  const MatX3d Q = random_points<MatX3d>(3000, 4);
  KdTree built(P);
  KdTree tree = std::move(built);  // movable: the index keeps pointing at P
  const auto many = tree.nearest_all(Q);
  const auto many_k = tree.knn_all(Q, 4);
  {
    const ThreadLimit one(1);
    const auto single = tree.nearest_all(Q);
    CHECK(single.index == many.index);
    CHECK(single.sqdist == many.sqdist);
    CHECK(tree.knn_all(Q, 4).index == many_k.index);
  }
  P.array() += 0.25;
  P.conservativeResize(3000, 3);
  tree.rebuild();
  CHECK(tree.size() == 3000);
  for (int q = 0; q < 200; ++q) CHECK(tree.nearest(Q.row(q)).index == brute_order(P, Q, q)[0]);
}

TEST_CASE("KdTree rejects queries of an empty tree and bad k") {
  const MatX3d empty(0, 3);
  const KdTree tree(empty);
  CHECK_THROWS_AS(tree.nearest(Eigen::RowVector3d(0, 0, 0)), InputError);
  CHECK_THROWS_AS(tree.nearest_all(MatX3d::Zero(2, 3)), InputError);
  const MatX3d P = random_points<MatX3d>(5, 1);
  const KdTree small(P);
  CHECK_THROWS_AS(small.knn(Eigen::RowVector3d(0, 0, 0), 6), InputError);
  CHECK_THROWS_AS(small.knn(Eigen::RowVector3d(0, 0, 0), 0), InputError);
  CHECK(small.knn(Eigen::RowVector3d(0, 0, 0), 5).index.size() == 5);
}

TEST_CASE("timing: KdTree build over 5000 points + 5000 1-NN queries, 1 thread") {
  const ThreadLimit one(1);
  const MatX3d P = random_points<MatX3d>(5000, 5);
  const MatX3d Q = random_points<MatX3d>(5000, 6);
  const MatX3f Pf = P.cast<float>(), Qf = Q.cast<float>();
  double best_build = 1e30, best_query = 1e30, best_build_f = 1e30, best_query_f = 1e30;
  for (int r = 0; r < 30; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const KdTree tree(P);
    const auto t1 = std::chrono::steady_clock::now();
    const auto nn = tree.nearest_all(Q);
    const auto t2 = std::chrono::steady_clock::now();
    const KdTreeF tree_f(Pf);
    const auto t3 = std::chrono::steady_clock::now();
    const auto nn_f = tree_f.nearest_all(Qf);
    const auto t4 = std::chrono::steady_clock::now();
    auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    best_build = std::min(best_build, ms(t0, t1));
    best_query = std::min(best_query, ms(t1, t2));
    best_build_f = std::min(best_build_f, ms(t2, t3));
    best_query_f = std::min(best_query_f, ms(t3, t4));
    // Float and double agree on random points except at rare near-ties.
    CHECK((nn.index.array() != nn_f.index.array()).count() < 50);
  }
  MESSAGE("double: build " << best_build << " ms + 5000 1-NN " << best_query << " ms; float: build " << best_build_f
                           << " ms + 5000 1-NN " << best_query_f << " ms (min of 30, 1 thread)");
}
