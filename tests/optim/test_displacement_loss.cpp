#include <doctest/doctest.h>

#include <cmath>

#include "optim/losses/displacement_loss.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;

TEST_CASE("displacement loss (eq. 3): the naive mean |r| + mean r^2 over all entries, gradient-checked") {
  Rng rng(5);
  const Md d_hat = random_matrix(40, 3, rng);
  const Md d = random_matrix(40, 3, rng);
  ad::Tape<double> tape;
  const double value = optim::displacement_loss(tape.constant(d_hat), tape.constant(d)).item();
  double l1 = 0, l2 = 0;
  for (Eigen::Index i = 0; i < d.rows(); ++i)
    for (Eigen::Index c = 0; c < 3; ++c) {
      const double r = d_hat(i, c) - d(i, c);
      l1 += std::abs(r);
      l2 += r * r;
    }
  CHECK(value == doctest::Approx(l1 / 120 + l2 / 120).epsilon(1e-14));
  CHECK(optim::displacement_loss(tape.constant(d), tape.constant(d)).item() == 0.0);
  // Gradient in both arguments; the residuals are kept away from the kink of |.| at 0.
  const Md residual = away_from_kinks(random_matrix(40, 3, rng), {0.0}, 1e-2);
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& x) { return optim::displacement_loss(x[0], x[1]); },
                 {d + residual, d});
}

TEST_CASE("displacement loss: shapes must match") {
  ad::Tape<float> tape;
  const auto a = tape.constant(4, 3, 1.0f), b = tape.constant(5, 3, 1.0f), empty = tape.constant(0, 3, 0.0f);
  CHECK_THROWS_AS(optim::displacement_loss(a, b), ad::ShapeError);
  CHECK_THROWS_AS(optim::displacement_loss(empty, empty), ad::ShapeError);
}
