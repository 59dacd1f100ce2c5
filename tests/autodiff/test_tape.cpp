#include <doctest/doctest.h>

#include <tbb/parallel_for.h>

#include "common/error.h"
#include "common/parallel.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

TEST_CASE("backward walks nodes in reverse; a value used twice accumulates both paths") {
  ad::Parameter<double> p("x", Md::Constant(1, 1, 3.0));
  ad::Tape<double> t;
  auto x = t.leaf(p);
  auto y = x * x + x * 2.0;  // dy/dx = 2x + 2 = 8
  t.backward(ad::sum(y));
  CHECK(p.grad(0, 0) == 8.0);
  // Gradients accumulate across backward passes until zeroed.
  t.clear();
  auto x2 = t.leaf(p);
  t.backward(ad::sum(x2 * 3.0));
  CHECK(p.grad(0, 0) == 11.0);
  p.zero_grad();
  CHECK(p.grad(0, 0) == 0.0);
}

TEST_CASE("no-grad scope, constants and frozen parameters record no backward") {
  ad::Parameter<double> p("w", Md::Constant(2, 2, 1.0));
  ad::Parameter<double> frozen("f", Md::Constant(2, 2, 2.0));
  frozen.requires_grad = false;
  ad::Tape<double> t;
  auto w = t.leaf(p);
  ad::Tensor<double> detached;
  {
    ad::NoGradGuard guard(t);
    detached = w * 5.0;
  }
  CHECK_FALSE(t.node(detached.id()).needs_grad);
  auto loss = ad::sum(w * t.leaf(frozen) + detached);
  t.backward(loss);
  CHECK(p.grad.isConstant(2.0));
  CHECK(frozen.grad.isZero());
  // A loss that depends on no parameter backpropagates nothing and does not throw.
  ad::Tape<double> t2;
  t2.backward(ad::sum(t2.constant(2, 2, 1.0)));
  CHECK_THROWS_AS(t2.backward(t2.constant(2, 2, 1.0)), ad::ShapeError);
}

TEST_CASE("a cleared tape reuses its buffers: same shapes, no new allocations") {
  ad::Parameter<float> v("v", ad::Matrix<float>::Random(100, 3));
  ad::Tape<float> t;
  auto step = [&] {
    t.clear();
    auto x = t.leaf(v);
    auto loss = ad::mean(ad::row_norm(ad::normalize_rows(x) - x));
    t.backward(loss);
    return loss.item();
  };
  step();
  std::vector<const float*> buffers;
  for (std::size_t i = 0; i < t.size(); ++i) buffers.push_back(t.node(static_cast<int>(i)).value.data());
  const std::size_t nodes = t.size();
  for (int k = 0; k < 5; ++k) step();
  CHECK(t.size() == nodes);
  for (std::size_t i = 0; i < t.size(); ++i) CHECK(t.node(static_cast<int>(i)).value.data() == buffers[i]);
  // A handle from before clear() is rejected, not silently reused.
  t.clear();
  ad::Tensor<float> stale(&t, 3);
  CHECK_THROWS_AS(ad::exp(stale), ad::ShapeError);
}

TEST_CASE("one tape per TBB task: parallel evaluation matches serial, gradients kept on each tape") {
  Rng rng(51);
  ad::Parameter<double> w("w", random_matrix(8, 4, rng));
  std::vector<Md> inputs;
  for (int k = 0; k < 16; ++k) inputs.push_back(random_matrix(10, 8, rng));
  auto grad_of = [&](int k, Md& out) {
    ad::Tape<double> t;
    auto y = ad::tanh(ad::matmul(t.constant(inputs[k]), t.leaf(w)));
    auto wt = y;  // keep the handle alive for clarity
    t.backward(ad::mean(ad::square(wt)), ad::LeafGradients::keep_on_tape);
    out = t.node(1).grad;  // node 1 is the leaf (node 0 the constant)
  };
  std::vector<Md> serial(16), parallel(16);
  for (int k = 0; k < 16; ++k) grad_of(k, serial[k]);
  tbb::parallel_for(0, 16, [&](int k) { grad_of(k, parallel[k]); });
  for (int k = 0; k < 16; ++k) CHECK(serial[k] == parallel[k]);
  CHECK(w.grad.isZero());  // keep_on_tape leaves the parameter alone
}

TEST_CASE("large kernels give identical bits with 1 and 2 threads") {
  Rng rng(52);
  ad::Matrix<float> a(512, 300), b(300, 200);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = static_cast<float>(rng.uniform(-1, 1));
  for (int i = 0; i < b.size(); ++i) b.data()[i] = static_cast<float>(rng.uniform(-1, 1));
  ad::Matrix<float> results[2], grads[2];
  float sums[2];
  for (int threads : {1, 2}) {
    ThreadLimit limit(threads);
    ad::Parameter<float> pa("a", a);
    ad::Tape<float> t;
    auto y = ad::gelu(ad::matmul(t.leaf(pa), t.constant(b)));
    auto loss = ad::sum(ad::layer_norm(y));
    t.backward(loss);
    results[threads - 1] = y.value();
    grads[threads - 1] = pa.grad;
    sums[threads - 1] = ad::sum(y).item();
  }
  CHECK(results[0] == results[1]);
  CHECK(grads[0] == grads[1]);
  CHECK(sums[0] == sums[1]);
}

TEST_CASE("compact keeps only the live tensors' values, as the first nodes; forward only") {
  ad::Tape<float> t;
  ad::NoGradGuard guard(t);
  const ad::Matrix<float> a = ad::Matrix<float>::Random(40, 3), b = ad::Matrix<float>::Random(40, 3);
  auto x = ad::exp(t.constant(a));
  auto y = ad::exp(t.constant(b)) * 2.0f;
  auto z = x + y;
  const ad::Matrix<float> y_value = y.value(), z_value = z.value();
  REQUIRE(t.size() > 3);
  const std::vector<ad::Tensor<float>> kept = t.compact(std::vector<ad::Tensor<float>>{z, y, z});
  REQUIRE(kept.size() == 3);
  CHECK(t.size() == 2);  // z given twice: one node
  CHECK(kept[0].id() == 0);
  CHECK(kept[1].id() == 1);
  CHECK(kept[2].id() == 0);
  CHECK(kept[0].value() == z_value);
  CHECK(kept[1].value() == y_value);
  CHECK(std::string(t.node(0).op) == "constant");
  // The pass goes on from the kept tensors; a handle past them is stale and rejected.
  CHECK((kept[0] - kept[1]).value() == z_value - y_value);
  CHECK_THROWS_AS(ad::exp(ad::Tensor<float>(&t, 5)), ad::ShapeError);
  // With gradient recording on, compacting would lose what backward needs: refused.
  ad::Tape<float> recording;
  auto w = recording.constant(a);
  CHECK_THROWS_AS(recording.compact(std::vector<ad::Tensor<float>>{w}), InternalError);
}
