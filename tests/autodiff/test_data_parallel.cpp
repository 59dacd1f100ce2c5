#include <doctest/doctest.h>

#include <cstring>

#include "autodiff/autodiff.h"
#include "autodiff/data_parallel.h"
#include "common/error.h"
#include "common/parallel.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;

namespace {

// A two-layer network on per-sample inputs; the loss of sample s.
struct Net {
  ad::Parameter<float> w1, b1, w2;
  std::vector<ad::Matrix<float>> x;
  explicit Net(int samples) {
    Rng rng(17);
    w1 = ad::Parameter<float>("w1", random_matrix(6, 16, rng).cast<float>());
    b1 = ad::Parameter<float>("b1", random_matrix(1, 16, rng).cast<float>());
    w2 = ad::Parameter<float>("w2", random_matrix(16, 3, rng).cast<float>());
    for (int s = 0; s < samples; ++s) x.push_back(random_matrix(50 + 10 * s, 6, rng).cast<float>());
  }
  std::vector<ad::Parameter<float>*> params() { return {&w1, &b1, &w2}; }
  ad::Tensor<float> loss(ad::Tape<float>& t, int s) {
    const auto h = ad::tanh(ad::add(ad::matmul(t.constant(x[static_cast<std::size_t>(s)]), t.leaf(w1)), t.leaf(b1)));
    return ad::mul(ad::mean(ad::square(ad::matmul(h, t.leaf(w2)))), 0.25f);
  }
  void zero() {
    for (auto* p : params()) p->zero_grad();
  }
};

bool same_bits(const ad::Matrix<float>& a, const ad::Matrix<float>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

}  // namespace

TEST_CASE("DataParallel: the gradient of sequential passes, bit for bit, whatever the thread count") {
  Net net(7);
  // Reference: one tape, one sample after the other, accumulating into the parameters.
  net.zero();
  ad::Tape<float> tape;
  std::vector<double> reference_losses;
  for (int s = 0; s < 7; ++s) {
    tape.clear();
    const auto l = net.loss(tape, s);
    reference_losses.push_back(l.item());
    tape.backward(l);
  }
  std::vector<ad::Matrix<float>> reference;
  for (auto* p : net.params()) reference.push_back(p->grad);
  for (int threads : {1, 2}) {
    ThreadLimit limit(threads);
    ad::DataParallel<float> dp(net.params());
    for (int repeat = 0; repeat < 2; ++repeat) {  // reused tapes and slots give the same bits
      net.zero();
      const std::vector<double> losses = dp.accumulate(7, [&](ad::Tape<float>& t, int s) { return net.loss(t, s); });
      CHECK(losses == reference_losses);
      const auto params = net.params();
      for (std::size_t k = 0; k < params.size(); ++k) {
        INFO(params[k]->name << " with " << threads << " thread(s)");
        CHECK(same_bits(params[k]->grad, reference[k]));
      }
      CHECK(dp.tapes() <= 7);
    }
  }
}

TEST_CASE("DataParallel: evaluate runs forward passes without gradients; a leaf outside the list is refused") {
  Net net(4);
  ad::DataParallel<float> dp({&net.w1, &net.b1});  // w2 missing
  std::vector<float> values(4);
  dp.evaluate(4, [&](ad::Tape<float>& t, int s) {
    const auto l = net.loss(t, s);
    CHECK_FALSE(t.needs_grad(l.id()));
    values[static_cast<std::size_t>(s)] = l.item();
  });
  ad::Tape<float> tape;
  CHECK(values[2] == net.loss(tape, 2).item());
  CHECK_THROWS_AS(dp.accumulate(4, [&](ad::Tape<float>& t, int s) { return net.loss(t, s); }), InternalError);
}

TEST_CASE("a parameter claimed by another tape cannot be accumulated into; claims end with the pass") {
  Net net(1);
  ad::Tape<float> tape;
  net.loss(tape, 0);
  tape.clear();
  tape.backward(net.loss(tape, 0));
  for (auto* p : net.params()) CHECK_FALSE(p->claim.held());
  // Simulate another tape in the middle of its backward pass over w2.
  const int other_tape = 0;
  REQUIRE(net.w2.claim.acquire(&other_tape));
  const ad::Matrix<float> before = net.w1.grad;
  tape.clear();
  CHECK_THROWS_WITH_AS(tape.backward(net.loss(tape, 0)), doctest::Contains("another tape is accumulating into parameter 'w2'"),
                       InternalError);
  CHECK(net.w1.grad == before);  // nothing was added
  CHECK_FALSE(net.w1.claim.held());  // what this pass had claimed is released
  CHECK(net.w2.claim.held());
  net.w2.claim.release(&other_tape);
  // Kept on the tape, nothing is claimed: parallel passes are allowed.
  REQUIRE(net.w2.claim.acquire(&other_tape));
  tape.clear();
  tape.backward(net.loss(tape, 0), ad::LeafGradients::keep_on_tape);
  net.w2.claim.release(&other_tape);
  // Copies of a parameter do not copy its claim.
  REQUIRE(net.w1.claim.acquire(&other_tape));
  const ad::Parameter<float> copy = net.w1;
  CHECK_FALSE(copy.claim.held());
  net.w1.claim.release(&other_tape);
}
