#include <doctest/doctest.h>

#include <cmath>

#include "common/error.h"
#include "nn/layers/cross_attention.h"
#include "nn/layers/edge_conv.h"
#include "nn/layers/geo_conv.h"
#include "nn/layers/mlp.h"
#include "nn/graph/pooling.h"
#include "tests/nn/layers/layer_check.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;
using P3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

namespace {

#define CHECK_LAYER_GRADIENT(...)                                      \
  do {                                                                 \
    const auto lc_result_ = ::pm::test::layer_gradcheck(__VA_ARGS__);  \
    INFO(lc_result_.where);                                            \
    CHECK(lc_result_.ok);                                              \
  } while (0)

// 5 nodes: a 4-cycle 0-1-2-3 with a chord 0-2, node 4 isolated.
nn::Graph small_graph() {
  geo::MatX2i e(5, 2);
  e << 0, 1, 1, 2, 2, 3, 3, 0, 0, 2;
  return nn::mesh_edge_graph(e, 5);
}

}  // namespace

TEST_CASE("Linear, LayerNorm and Mlp: shapes and gradients with respect to inputs and weights") {
  Rng rng(11);
  nn::Linear<double> lin("lin", 3, 4, rng);
  CHECK(lin.weight().name == "lin.weight");
  const Md x = random_matrix(5, 3, rng);
  lin.bias().value = random_matrix(1, 4, rng);  // a non-zero bias is checked too
  CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return lin.forward(in[0]); },
                       lin.parameters(), {x});
  nn::LayerNorm<double> ln("ln", 3);
  ln.parameters()[0]->value = random_matrix(1, 3, rng, 0.5, 1.5);
  CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ln.forward(in[0]); },
                       ln.parameters(), {x});
  nn::Mlp<double>::Options mo;
  mo.activation = nn::Activation::gelu;  // smooth: no kinks for finite differences
  nn::Mlp<double> mlp("mlp", {3, 6, 2}, rng, mo);
  CHECK(mlp.parameters().size() == 6);
  ad::Tape<double> t;
  CHECK(mlp.forward(t.constant(x)).value().rows() == 5);
  CHECK(mlp.forward(t.constant(x)).value().cols() == 2);
  CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return mlp.forward(in[0]); },
                       mlp.parameters(), {x});
  // Dropout acts in train mode only, and needs an Rng there.
  mo.dropout = 0.5;
  nn::Mlp<double> dropped("d", {3, 64, 2}, rng, mo);
  Rng drop_rng(1);
  const Md eval = dropped.forward(t.constant(x)).value();
  CHECK((dropped.forward(t.constant(x), ad::Mode::eval).value() - eval).norm() == 0.0);
  CHECK((dropped.forward(t.constant(x), ad::Mode::train, &drop_rng).value() - eval).norm() > 0.0);
  CHECK_THROWS_AS(dropped.forward(t.constant(x), ad::Mode::train), InputError);
}

TEST_CASE("EdgeConv: the fused identity equals the textbook edge features, and is gradient-checked") {
  Rng rng(12);
  const nn::Graph g = small_graph();
  const Md x = random_matrix(5, 3, rng);
  for (nn::Activation act : {nn::Activation::leaky_relu, nn::Activation::gelu, nn::Activation::none}) {
    nn::EdgeConv<double>::Options o;
    o.activation = act;
    o.normalization = nn::Normalization::none;
    nn::EdgeConv<double> ec("ec", 3, 4, rng, o);
    ec.parameters()[1]->value = random_matrix(1, 4, rng);
    ad::Tape<double> t;
    const Md fused = ec.forward(t.constant(x), g).value();
    const Md reference = nn::edge_conv_reference(t.constant(x), g, t.constant(ec.parameters()[0]->value),
                                                 t.constant(ec.parameters()[1]->value), act).value();
    CHECK(fused.rows() == 5);
    CHECK(fused.cols() == 4);
    // Rows with neighbours agree; the isolated node 4 gets act(a_4) (segment_max alone gives 0).
    CHECK((fused.topRows(4) - reference.topRows(4)).norm() < 1e-12);
  }
  nn::EdgeConv<double>::Options o;
  o.activation = nn::Activation::gelu;
  nn::EdgeConv<double> ec("ec", 3, 4, rng, o);  // with LayerNorm
  CHECK(ec.parameters().size() == 4);
  CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ec.forward(in[0], g); },
                       ec.parameters(), {x});
  // Leaky ReLU path: fine generic inputs keep the max and the kink away from ties.
  o.activation = nn::Activation::leaky_relu;
  o.normalization = nn::Normalization::none;
  nn::EdgeConv<double> ec2("ec2", 3, 4, rng, o);
  CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ec2.forward(in[0], g); },
                       ec2.parameters(), {x});
}

TEST_CASE("Cross-attention: segment-aware, naive per-segment reference, gradients with 2 heads") {
  Rng rng(13);
  nn::CrossAttention<double> att("att", 3, 2, 4, 2, rng);
  CHECK(att.parameters().size() == 8);
  const Md q = random_matrix(5, 3, rng), kv = random_matrix(6, 2, rng);
  const std::vector<int> qo = {0, 2, 5}, ko = {0, 4, 6};  // two samples: 2 and 3 queries, 4 and 2 keys
  ad::Tape<double> t;
  const Md out = att.forward(t.constant(q), t.constant(kv), qo, ko).value();
  CHECK(out.rows() == 5);
  CHECK(out.cols() == 4);
  // Naive reference from the weights.
  auto W = [&](int k) { return att.parameters()[static_cast<std::size_t>(k)]->value; };
  const Md Q = (q * W(0)).rowwise() + Md(W(1)).row(0), K = (kv * W(2)).rowwise() + Md(W(3)).row(0);
  const Md V = (kv * W(4)).rowwise() + Md(W(5)).row(0);
  Md mixed(5, 4);
  for (int s = 0; s < 2; ++s)
    for (int h = 0; h < 2; ++h)
      for (int i = qo[s]; i < qo[s + 1]; ++i) {
        Eigen::VectorXd score(ko[s + 1] - ko[s]);
        for (int j = ko[s]; j < ko[s + 1]; ++j) score(j - ko[s]) = Q.row(i).segment(2 * h, 2).dot(K.row(j).segment(2 * h, 2)) / std::sqrt(2.0);
        const Eigen::VectorXd a = (score.array() - score.maxCoeff()).exp() / (score.array() - score.maxCoeff()).exp().sum();
        Eigen::RowVectorXd o = Eigen::RowVectorXd::Zero(2);
        for (int j = ko[s]; j < ko[s + 1]; ++j) o += a(j - ko[s]) * V.row(j).segment(2 * h, 2);
        mixed.row(i).segment(2 * h, 2) = o;
      }
  const Md expected = (mixed * W(6)).rowwise() + Md(W(7)).row(0);
  CHECK((out - expected).norm() < 1e-12);
  // Changing the keys of sample 1 leaves sample 0's outputs untouched.
  Md kv2 = kv;
  kv2.row(5) *= 3.0;
  const Md out2 = att.forward(t.constant(q), t.constant(kv2), qo, ko).value();
  CHECK((out2.topRows(2) - out.topRows(2)).norm() == 0.0);
  CHECK((out2.bottomRows(3) - out.bottomRows(3)).norm() > 0.0);
  CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return att.forward(in[0], in[1], qo, ko); },
                       att.parameters(), {q, kv});
  CHECK_THROWS_AS(att.forward(t.constant(q), t.constant(kv), std::vector<int>{0, 5}, ko), InputError);
  CHECK_THROWS_AS(nn::CrossAttention<double>("bad", 3, 2, 5, 2, rng), InputError);
}

TEST_CASE("GeoConv: RBF gates, naive loop, gradients; level pooling and unpooling") {
  Rng rng(14);
  const nn::Graph g = nn::with_self_loops(small_graph());
  P3 v(5, 3);
  for (int i = 0; i < v.size(); ++i) v.data()[i] = rng.uniform(-1, 1);
  const double sigma = 0.7;
  const std::vector<double> gates = nn::rbf_gates(v, g, sigma);
  for (int e = 0; e < g.num_edges(); ++e) {
    const double d2 = (v.row(g.target[e]) - v.row(g.source[e])).squaredNorm();
    CHECK(gates[e] == doctest::Approx(std::exp(-d2 / (2 * sigma * sigma))));
    if (g.target[e] == g.source[e]) CHECK(gates[e] == 1.0);
  }
  const std::vector<double> squared = nn::rbf_gates(v, g, sigma, nn::GateMode::squared);
  CHECK(squared[1] == doctest::Approx(gates[1] * gates[1]));
  CHECK_THROWS_AS(nn::rbf_gates(v, g, 0.0), InputError);
  for (auto [in, out] : {std::pair{3, 4}, std::pair{4, 2}}) {  // both product orders
    nn::GeoConv<double> conv("geo", in, out, rng);
    conv.parameters()[1]->value = random_matrix(1, out, rng);
    const Md x = random_matrix(5, in, rng);
    ad::Tape<double> t;
    const Md y = conv.forward(t.constant(x), g, std::span<const double>(gates)).value();
    const Md W = conv.parameters()[0]->value, b = conv.parameters()[1]->value;
    for (int i = 0; i < 5; ++i) {
      Eigen::RowVectorXd expected = b.row(0);
      for (int e = g.offset[i]; e < g.offset[i + 1]; ++e) expected += gates[e] * x.row(g.source[e]) * W;
      CHECK((y.row(i) - expected).norm() < 1e-12);
    }
    CHECK_LAYER_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& inp) {
      return conv.forward(inp[0], g, std::span<const double>(gates)); }, conv.parameters(), {x});
  }
  // Pool 5 -> 2 and unpool back, as means over the maps.
  const nn::LevelMap pool = nn::level_map({{0, 1, 3}, {2, 4}}, 5);
  const nn::LevelMap unpool = nn::level_map({{0}, {0, 1}, {1}, {0}, {1}}, 2);
  const Md x = random_matrix(5, 2, rng);
  ad::Tape<double> t;
  const Md pooled = nn::apply_level_map(t.constant(x), pool, std::span<const double>(pool.weight)).value();
  CHECK((pooled.row(0) - (x.row(0) + x.row(1) + x.row(3)) / 3).norm() < 1e-15);
  const Md up = nn::apply_level_map(t.constant(pooled), unpool, std::span<const double>(unpool.weight)).value();
  CHECK((up.row(1) - (pooled.row(0) + pooled.row(1)) / 2).norm() < 1e-15);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) {
    return nn::apply_level_map(nn::apply_level_map(in[0], pool, std::span<const double>(pool.weight)), unpool,
                               std::span<const double>(unpool.weight)); }, {x});
  const nn::LevelMap twice = nn::repeat_level_map(pool, 2);
  CHECK(twice.graph.num_nodes == 4);
  CHECK(twice.graph.num_sources == 10);
}
