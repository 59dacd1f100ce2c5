#include "tests/support/gradcheck.h"

#include <cmath>
#include <sstream>

namespace pm::test {

namespace {

// sum(W .* f(inputs)) evaluated without recording gradients.
double projected_value(const Builder& f, const std::vector<Md>& inputs, Md& W, Rng& rng) {
  ad::Tape<double> tape;
  ad::NoGradGuard guard(tape);
  std::vector<TensorD> xs;
  for (const auto& m : inputs) xs.push_back(tape.constant(m));
  const Md& out = f(tape, xs).value();
  if (W.rows() != out.rows() || W.cols() != out.cols()) W = random_matrix(out.rows(), out.cols(), rng, 0.5, 1.5);
  return out.cwiseProduct(W).sum();
}

}  // namespace

Md random_matrix(ad::Index rows, ad::Index cols, Rng& rng, double lo, double hi) {
  Md m(rows, cols);
  for (ad::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(lo, hi);
  return m;
}

Md away_from_kinks(Md m, const std::vector<double>& kinks, double margin) {
  for (ad::Index i = 0; i < m.size(); ++i)
    for (double k : kinks) {
      double& x = m.data()[i];
      if (std::abs(x - k) < margin) x = x < k ? k - margin : k + margin;
    }
  return m;
}

GradCheckResult gradcheck(const Builder& f, const std::vector<Md>& inputs, const GradCheckOptions& options) {
  Rng rng(options.seed);
  Md W;
  projected_value(f, inputs, W, rng);  // fixes W's shape and values

  // Backprop: L = sum(W .* f(x)).
  std::vector<ad::Parameter<double>> params;
  params.reserve(inputs.size());
  for (std::size_t k = 0; k < inputs.size(); ++k) params.emplace_back(std::to_string(k), inputs[k]);
  ad::Tape<double> tape;
  std::vector<TensorD> xs;
  for (auto& p : params) xs.push_back(tape.leaf(p));
  TensorD out = f(tape, xs);
  TensorD loss = ad::sum(ad::mul(out, tape.constant(W)));
  tape.backward(loss);

  GradCheckResult result;
  std::vector<Md> shifted = inputs;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    for (ad::Index i = 0; i < inputs[k].size(); ++i) {
      const double x0 = inputs[k].data()[i];
      shifted[k].data()[i] = x0 + options.eps;
      const double up = projected_value(f, shifted, W, rng);
      shifted[k].data()[i] = x0 - options.eps;
      const double down = projected_value(f, shifted, W, rng);
      shifted[k].data()[i] = x0;
      const double numeric = (up - down) / (2 * options.eps);
      const double analytic = params[k].grad.data()[i];
      const double err = std::abs(analytic - numeric);
      ++result.checked;
      result.max_error = std::max(result.max_error, err);
      if (err > options.atol + options.rtol * std::max(std::abs(analytic), std::abs(numeric)) && result.ok) {
        result.ok = false;
        std::ostringstream s;
        s.precision(10);
        s << "input " << k << " (" << i / inputs[k].cols() << "," << i % inputs[k].cols() << "): analytic "
          << analytic << " numeric " << numeric;
        result.where = s.str();
      }
    }
  }
  if (result.ok) {
    result.where = std::to_string(result.checked);
    result.where += " elements checked, all within tolerance";
  }
  return result;
}

}  // namespace pm::test
