#include <doctest/doctest.h>

#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

TEST_CASE("layer norm: zero mean, unit variance per row, gradient") {
  Rng rng(41);
  const Md x = random_matrix(4, 6, rng, -3, 3);
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::layer_norm(in[0], 1e-5); }, {x},
                 GradCheckOptions{.eps = 1e-6, .rtol = 1e-5, .atol = 1e-7});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::layer_norm(in[0], 1e-5); },
                 {random_matrix(1, 3, rng)}, GradCheckOptions{.eps = 1e-6, .rtol = 1e-5, .atol = 1e-7});
  ad::Tape<double> t;
  const Md y = ad::layer_norm(t.constant(x), 0.0).value();
  for (int r = 0; r < 4; ++r) {
    CHECK(std::abs(y.row(r).mean()) < 1e-14);
    CHECK(y.row(r).array().square().mean() == doctest::Approx(1.0).epsilon(1e-12));
  }
  // A constant row normalises to zeros (eps keeps it finite).
  CHECK(ad::layer_norm(t.constant(Md::Constant(2, 5, 3.0))).value().isZero());
}

TEST_CASE("dropout: train drops about p and rescales, eval is the identity, gradient uses the same mask") {
  Rng rng(42);
  ad::Tape<double> t;
  const Md ones = Md::Ones(200, 50);
  auto x = t.constant(ones);
  Rng mask_rng(5);
  const Md y = ad::dropout(x, 0.3, ad::Mode::train, mask_rng).value();
  const double kept = (y.array() > 0).cast<double>().mean();
  CHECK(kept == doctest::Approx(0.7).epsilon(0.03));
  CHECK(y.mean() == doctest::Approx(1.0).epsilon(0.05));
  CHECK(ad::dropout(x, 0.3, ad::Mode::eval, mask_rng).id() == x.id());
  // With a fixed mask stream the op is a deterministic function: gradient-check it.
  const Md a = random_matrix(4, 5, rng);
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) {
    Rng r(9);
    return ad::dropout(in[0], 0.4, ad::Mode::train, r);
  }, {a});
  CHECK_THROWS_AS(ad::dropout(x, 1.0, ad::Mode::train, mask_rng), ad::ShapeError);
}
