#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "nn/graph/graph.h"
#include "nn/graph/graph_ops.h"
#include "nn/layers/row_softmax.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;
using P3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

namespace {

P3 random_points(int n, Rng& rng) {
  P3 p(n, 3);
  for (int i = 0; i < p.size(); ++i) p.data()[i] = rng.uniform(-1, 1);
  return p;
}

// A 4-vertex tetrahedron's edges and a 2-node graph with an isolated node.
geo::MatX2i tet_edges() {
  geo::MatX2i e(6, 2);
  e << 0, 1, 0, 2, 0, 3, 1, 2, 1, 3, 2, 3;
  return e;
}

}  // namespace

TEST_CASE("graph_from_pairs: CSR by target, sorted sources, range checks") {
  const std::vector<int> target = {2, 0, 2, 1, 2}, source = {1, 3, 0, 0, 3};
  const nn::Graph g = nn::graph_from_pairs(4, 4, target, source);
  CHECK(g.offset == std::vector<int>{0, 1, 2, 5, 5});
  CHECK(g.source == std::vector<int>{3, 0, 0, 1, 3});
  CHECK(g.target == std::vector<int>{0, 1, 2, 2, 2});
  CHECK(g.degree(3) == 0);
  CHECK_THROWS_AS(nn::graph_from_pairs(2, 4, target, source), InputError);
  CHECK_THROWS_AS(nn::graph_from_pairs(4, 4, target, std::vector<int>{1}), InputError);
}

TEST_CASE("mesh edge graph is symmetric; batching offsets nodes and sources") {
  const nn::Graph g = nn::mesh_edge_graph(tet_edges(), 4);
  CHECK(g.num_edges() == 12);
  for (int i = 0; i < 4; ++i) CHECK(g.degree(i) == 3);
  const nn::Graph loops = nn::with_self_loops(g);
  CHECK(loops.num_edges() == 16);
  CHECK(std::is_sorted(loops.source.begin() + loops.offset[2], loops.source.begin() + loops.offset[3]));
  const nn::Graph b = nn::batch_graphs({g, loops});
  CHECK(b.num_nodes == 8);
  CHECK(b.num_edges() == 28);
  for (int e = 12; e < 28; ++e) CHECK(b.source[e] >= 4);
  for (int i = 0; i < 8; ++i)
    for (int e = b.offset[i]; e < b.offset[i + 1]; ++e) CHECK(b.target[e] == i);
  CHECK_THROWS_AS(nn::mesh_edge_graph(geo::MatX2i::Constant(1, 2, 1), 4), InputError);
}

TEST_CASE("k-NN graph of a batch of clouds of different sizes against a naive search") {
  Rng rng(3);
  const P3 p = random_points(37, rng);
  const std::vector<int> offsets = {0, 20, 23, 37};  // 20, 3 and 14 points
  const int k = 4;
  const nn::Graph g = nn::knn_graph(p, offsets, k);
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s)
    for (int i = offsets[s]; i < offsets[s + 1]; ++i) {
      const int size = offsets[s + 1] - offsets[s];
      CHECK(g.degree(i) == std::min(k, size - 1));
      // Every neighbour is in the same cloud, not i, and no non-neighbour is strictly closer.
      double farthest = 0;
      for (int e = g.offset[i]; e < g.offset[i + 1]; ++e) {
        const int j = g.source[e];
        CHECK(j != i);
        CHECK((j >= offsets[s] && j < offsets[s + 1]));
        farthest = std::max(farthest, (p.row(i) - p.row(j)).squaredNorm());
      }
      for (int j = offsets[s]; j < offsets[s + 1]; ++j) {
        const bool is_neighbor = std::count(g.source.begin() + g.offset[i], g.source.begin() + g.offset[i + 1], j) > 0;
        if (!is_neighbor && j != i) CHECK((p.row(i) - p.row(j)).squaredNorm() >= farthest);
      }
    }
  CHECK_THROWS_AS(nn::knn_graph(p, std::vector<int>{0, 10}, 3), InputError);
  CHECK_THROWS_AS(nn::knn_graph(p, offsets, 0), InputError);
}

TEST_CASE("neighbor_max and neighbor_weighted_sum: naive loops, gradients, isolated nodes") {
  Rng rng(5);
  // 5 targets over 6 sources (a pooling-like map), node 3 without neighbours.
  const std::vector<int> target = {0, 0, 1, 2, 2, 2, 4, 4}, source = {1, 5, 0, 2, 3, 4, 5, 0};
  const nn::Graph g = nn::graph_from_pairs(5, 6, target, source);
  const Md x = random_matrix(6, 3, rng);
  const std::vector<double> w = {0.5, 1.5, -0.7, 0.2, 0.9, 1.1, 0.3, 0.8};
  // The weights follow CSR order; build the naive sum in that order too.
  ad::Tape<double> t;
  const Md mx = nn::neighbor_max(t.constant(x), g).value();
  const Md ws = nn::neighbor_weighted_sum(t.constant(x), g, std::span<const double>(w)).value();
  for (int i = 0; i < 5; ++i) {
    Eigen::RowVectorXd m = Eigen::RowVectorXd::Zero(3), s = Eigen::RowVectorXd::Zero(3);
    for (int e = g.offset[i]; e < g.offset[i + 1]; ++e) {
      m = e == g.offset[i] ? Eigen::RowVectorXd(x.row(g.source[e])) : Eigen::RowVectorXd(m.cwiseMax(x.row(g.source[e])));
      s += w[e] * x.row(g.source[e]);
    }
    CHECK((mx.row(i) - m).norm() == 0.0);
    CHECK((ws.row(i) - s).norm() < 1e-14);
  }
  CHECK(mx.row(3).isZero());
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return nn::neighbor_max(in[0], g); }, {x});
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) {
    return nn::neighbor_weighted_sum(in[0], g, std::span<const double>(w)); }, {x});
  CHECK_THROWS_AS(nn::neighbor_max(t.constant(Md(4, 3)), g), ad::ShapeError);
  CHECK_THROWS_AS(nn::neighbor_weighted_sum(t.constant(x), g, std::span<const double>(w.data(), 3)), ad::ShapeError);
}

TEST_CASE("row_softmax: rows sum to 1, matches a naive loop, gradient") {
  Rng rng(6);
  const Md a = random_matrix(4, 5, rng, -3, 3);
  ad::Tape<double> t;
  const Md y = nn::row_softmax(t.constant(a)).value();
  for (int r = 0; r < 4; ++r) {
    double z = 0;
    for (int c = 0; c < 5; ++c) z += std::exp(a(r, c));
    for (int c = 0; c < 5; ++c) CHECK(y(r, c) == doctest::Approx(std::exp(a(r, c)) / z).epsilon(1e-14));
  }
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return nn::row_softmax(in[0]); }, {a});
  CHECK(nn::row_softmax(t.constant(Md(3, 0))).value().cols() == 0);
}
