// The one gradient-check harness for every op, layer and loss (STYLE.md habit 4, after ggml's
// test-backend-ops): backprop in double against central differences.
//
// The function under test may return any shape; the harness reduces it to a scalar with fixed
// random weights, L = sum(W .* f(x)), so every output element's gradient is exercised.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "autodiff/autodiff.h"
#include "common/rng.h"

namespace pm::test {

using Md = ad::Matrix<double>;
using TensorD = ad::Tensor<double>;
using Builder = std::function<TensorD(ad::Tape<double>&, const std::vector<TensorD>&)>;

struct GradCheckOptions {
  double eps = 1e-6;    // central-difference step
  double rtol = 1e-6;   // per-op tolerances: |analytic - numeric| <= atol + rtol * max(|a|, |n|)
  double atol = 1e-8;
  std::uint64_t seed = 7;  // for the projection weights W
};

struct GradCheckResult {
  bool ok = true;
  double max_error = 0;  // largest |analytic - numeric| found
  std::string where;     // first failing element, e.g. "input 1 (3,2): analytic 0.5 numeric 0.7"
  std::size_t checked = 0;
};

GradCheckResult gradcheck(const Builder& f, const std::vector<Md>& inputs, const GradCheckOptions& options = {});

// Uniform random values in [lo, hi) from a seeded stream.
Md random_matrix(ad::Index rows, ad::Index cols, Rng& rng, double lo = -1.0, double hi = 1.0);

// Moves every value closer than `margin` to one of `kinks` out to kink +- margin, so finite
// differences never straddle a non-differentiable point.
Md away_from_kinks(Md m, const std::vector<double>& kinks, double margin = 1e-3);

}  // namespace pm::test

// doctest helper: CHECK_GRADIENT(f, inputs [, options]) reports where the check failed.
#define CHECK_GRADIENT(...)                                       \
  do {                                                            \
    const auto gc_result_ = ::pm::test::gradcheck(__VA_ARGS__);  \
    INFO(gc_result_.where);                                       \
    CHECK(gc_result_.ok);                                         \
  } while (0)
