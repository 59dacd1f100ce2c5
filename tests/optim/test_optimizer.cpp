#include <doctest/doctest.h>

#include <cmath>

#include "autodiff/autodiff.h"
#include "common/error.h"
#include "common/rng.h"
#include "optim/optimizer.h"
#include "optim/schedule.h"

using namespace pm;
namespace ad = pm::ad;
using Md = ad::Matrix<double>;

TEST_CASE("one Adam step equals the hand-computed update") {
  ad::Parameter<double> p("p", Md::Constant(1, 2, 1.0));
  p.grad << 0.5, -2.0;
  optim::Adam<double> adam({&p}, {.lr = 0.1, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8});
  adam.step();
  // t = 1: m = 0.1 g, v = 0.001 g^2, m_hat = g, v_hat = g^2 -> step = lr * g / (|g| + eps)
  CHECK(p.value(0, 0) == doctest::Approx(1.0 - 0.1 * 0.5 / (0.5 + 1e-8)).epsilon(1e-14));
  CHECK(p.value(0, 1) == doctest::Approx(1.0 + 0.1 * 2.0 / (2.0 + 1e-8)).epsilon(1e-14));
  // t = 2 with a new gradient, computed by hand from the recurrences.
  p.grad << 1.0, 1.0;
  adam.step();
  const double m = 0.9 * 0.05 + 0.1 * 1.0, v = 0.999 * 0.001 * 0.25 + 0.001 * 1.0;
  const double step = 0.1 * (m / (1 - 0.81)) / (std::sqrt(v / (1 - 0.999 * 0.999)) + 1e-8);
  CHECK(p.value(0, 0) == doctest::Approx(1.0 - 0.1 * 0.5 / (0.5 + 1e-8) - step).epsilon(1e-12));
}

TEST_CASE("SGD with momentum follows the recurrence v = mu v + g, p -= lr v") {
  ad::Parameter<double> p("p", Md::Constant(1, 1, 0.0));
  optim::Sgd<double> sgd({&p}, {.lr = 0.5, .momentum = 0.9});
  p.grad(0, 0) = 1.0;
  sgd.step();
  CHECK(p.value(0, 0) == doctest::Approx(-0.5));
  sgd.step();  // v = 1.9
  CHECK(p.value(0, 0) == doctest::Approx(-0.5 - 0.95));
  CHECK_THROWS_AS(optim::Sgd<double>({&p}, {.lr = 0.1, .momentum = 1.0}), InputError);
}

TEST_CASE("Adam and SGD converge on an ill-conditioned quadratic through the tape") {
  Md target(1, 3);
  target << 1.0, -2.0, 0.5;
  Md scale(1, 3);
  scale << 1.0, 10.0, 0.1;
  auto run = [&](auto& opt, ad::Parameter<double>& x, int steps) {
    ad::Tape<double> tape;
    for (int i = 0; i < steps; ++i) {
      tape.clear();
      auto d = tape.leaf(x) - tape.constant(target);
      auto loss = ad::sum(ad::square(d) * tape.constant(scale));
      opt.zero_grad();
      tape.backward(loss);
      opt.step();
    }
    return (x.value - target).norm();
  };
  ad::Parameter<double> xa("x", Md::Zero(1, 3));
  optim::Adam<double> adam({&xa}, {.lr = 0.05});
  CHECK(run(adam, xa, 2000) < 1e-4);
  ad::Parameter<double> xs("x", Md::Zero(1, 3));
  optim::Sgd<double> sgd({&xs}, {.lr = 0.04, .momentum = 0.9});
  CHECK(run(sgd, xs, 3000) < 1e-4);
}

TEST_CASE("gradient clipping scales to the maximum global norm") {
  ad::Parameter<double> a("a", Md::Zero(1, 2)), b("b", Md::Zero(1, 1));
  a.grad << 3.0, 0.0;
  b.grad << 4.0;
  CHECK(optim::clip_grad_norm<double>({&a, &b}, 1.0) == doctest::Approx(5.0));
  CHECK(a.grad(0, 0) == doctest::Approx(0.6));
  CHECK(b.grad(0, 0) == doctest::Approx(0.8));
  CHECK(optim::clip_grad_norm<double>({&a, &b}, 10.0) == doctest::Approx(1.0));
  CHECK(a.grad(0, 0) == doctest::Approx(0.6));
}

TEST_CASE("learning-rate schedules") {
  optim::StepSchedule step{.base = 1.0, .step_size = 10, .gamma = 0.5};
  CHECK(step(0) == 1.0);
  CHECK(step(9) == 1.0);
  CHECK(step(10) == 0.5);
  CHECK(step(25) == 0.25);
  optim::CosineSchedule cos{.base = 1.0, .min = 0.1, .total = 100, .warmup = 10};
  CHECK(cos(0) == doctest::Approx(0.1));
  CHECK(cos(9) == doctest::Approx(1.0));
  CHECK(cos(10) == doctest::Approx(1.0));
  CHECK(cos(55) == doctest::Approx(0.55));
  CHECK(cos(100) == doctest::Approx(0.1));
  CHECK(cos(1000) == doctest::Approx(0.1));
  for (long t = 11; t < 100; ++t) CHECK(cos(t) <= cos(t - 1));
}

namespace {

// PyTorch's torch.optim.SGD and AdamW step, written out naively in double for one parameter
// vector: the references the two optimisers are compared with.
struct NaiveSgd {
  double lr, momentum, weight_decay;
  bool nesterov;
  std::vector<double> velocity;
  bool first = true;
  void step(std::vector<double>& p, const std::vector<double>& grad) {
    if (velocity.empty()) velocity.assign(p.size(), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      double g = grad[i] + weight_decay * p[i];
      if (momentum != 0) {
        velocity[i] = first ? g : momentum * velocity[i] + g;  // buf = g at the first step
        g = nesterov ? g + momentum * velocity[i] : velocity[i];
      }
      p[i] -= lr * g;
    }
    first = false;
  }
};

struct NaiveAdamW {
  double lr, beta1, beta2, eps, weight_decay;
  std::vector<double> m, v;
  int t = 0;
  void step(std::vector<double>& p, const std::vector<double>& g) {
    if (m.empty()) m.assign(p.size(), 0.0), v.assign(p.size(), 0.0);
    ++t;
    for (std::size_t i = 0; i < p.size(); ++i) {
      p[i] *= 1.0 - lr * weight_decay;  // decoupled: before, and apart from, the moments
      m[i] = beta1 * m[i] + (1 - beta1) * g[i];
      v[i] = beta2 * v[i] + (1 - beta2) * g[i] * g[i];
      const double m_hat = m[i] / (1 - std::pow(beta1, t)), v_hat = v[i] / (1 - std::pow(beta2, t));
      p[i] -= lr * m_hat / (std::sqrt(v_hat) + eps);
    }
  }
};

std::vector<double> values_of(const Md& m) { return {m.data(), m.data() + m.size()}; }

}  // namespace

TEST_CASE("SGD with Nesterov momentum and weight decay equals PyTorch's update, written out naively") {
  struct Config {
    double momentum, weight_decay;
    bool nesterov;
  };
  for (const Config c : {Config{0.9, 0.0, true}, Config{0.0, 0.1, false}, Config{0.9, 0.1, false}, Config{0.8, 0.05, true}}) {
    CAPTURE(c.momentum);
    CAPTURE(c.weight_decay);
    CAPTURE(c.nesterov);
    Rng rng(3);
    ad::Parameter<double> p("p", Md::Constant(2, 3, 0.0));
    for (Eigen::Index i = 0; i < p.value.size(); ++i) p.value.data()[i] = rng.uniform(-2, 2);
    std::vector<double> reference = values_of(p.value);
    optim::Sgd<double> sgd({&p}, {.lr = 0.3, .momentum = c.momentum, .nesterov = c.nesterov, .weight_decay = c.weight_decay});
    NaiveSgd naive{0.3, c.momentum, c.weight_decay, c.nesterov, {}};
    for (int step = 0; step < 6; ++step) {
      for (Eigen::Index i = 0; i < p.grad.size(); ++i) p.grad.data()[i] = rng.uniform(-1, 1);
      naive.step(reference, values_of(p.grad));
      sgd.step();
      for (std::size_t i = 0; i < reference.size(); ++i) CHECK(p.value.data()[i] == doctest::Approx(reference[i]).epsilon(1e-13));
    }
  }
  // By hand, constant gradient 1, lr 0.5, momentum 0.9: Nesterov steps 0.5 (1 + 0.9) = 0.95, then
  // 0.5 (1 + 0.9 * 1.9) = 1.355; weight decay alone shrinks a parameter with zero gradient.
  ad::Parameter<double> n("n", Md::Constant(1, 1, 0.0));
  optim::Sgd<double> nesterov({&n}, {.lr = 0.5, .momentum = 0.9, .nesterov = true});
  n.grad(0, 0) = 1.0;
  nesterov.step();
  CHECK(n.value(0, 0) == doctest::Approx(-0.95));
  nesterov.step();
  CHECK(n.value(0, 0) == doctest::Approx(-0.95 - 1.355));
  ad::Parameter<double> d("d", Md::Constant(1, 1, 2.0));
  optim::Sgd<double> decay({&d}, {.lr = 0.5, .weight_decay = 0.1});
  decay.step();
  CHECK(d.value(0, 0) == doctest::Approx(2.0 - 0.5 * 0.1 * 2.0));
}

TEST_CASE("Adam's weight decay is decoupled (AdamW): PyTorch's update, and a pure decay at zero gradient") {
  Rng rng(4);
  ad::Parameter<double> p("p", Md::Constant(3, 2, 0.0));
  for (Eigen::Index i = 0; i < p.value.size(); ++i) p.value.data()[i] = rng.uniform(-2, 2);
  std::vector<double> reference = values_of(p.value);
  optim::Adam<double> adam({&p}, {.lr = 0.05, .weight_decay = 0.2});
  NaiveAdamW naive{0.05, 0.9, 0.999, 1e-8, 0.2, {}, {}};
  for (int step = 0; step < 6; ++step) {
    for (Eigen::Index i = 0; i < p.grad.size(); ++i) p.grad.data()[i] = rng.uniform(-1, 1);
    naive.step(reference, values_of(p.grad));
    adam.step();
    for (std::size_t i = 0; i < reference.size(); ++i) CHECK(p.value.data()[i] == doctest::Approx(reference[i]).epsilon(1e-12));
  }
  // Zero gradient: the moments stay zero, so each step only multiplies by 1 - lr wd, whatever
  // the scale of the parameter (an L2 term in the gradient would be normalised away by Adam).
  for (const double scale : {1e-3, 1.0, 1e3}) {
    ad::Parameter<double> q("q", Md::Constant(1, 1, scale));
    optim::Adam<double> decay({&q}, {.lr = 0.1, .weight_decay = 0.5});
    for (int step = 0; step < 3; ++step) decay.step();
    CHECK(q.value(0, 0) == doctest::Approx(scale * std::pow(1.0 - 0.1 * 0.5, 3)).epsilon(1e-14));
  }
}

TEST_CASE("Adam state: a run interrupted and continued from its state ends with the same bits") {
  auto run = [](int steps, const optim::Adam<float>::State* from, optim::Adam<float>::State* out, ad::Matrix<float> start) {
    ad::Parameter<float> p("p", start);
    optim::Adam<float> adam({&p}, optim::AdamOptions{.lr = 0.05});
    if (from) adam.set_state(*from);
    for (int k = 0; k < steps; ++k) {
      p.grad = p.value.array().cube() - 0.3f;  // gradient of sum(p^4 / 4 - 0.3 p)
      adam.step();
    }
    if (out) *out = adam.state();
    return p.value;
  };
  ad::Matrix<float> start(2, 2);
  start << 1.0f, -2.0f, 0.5f, 3.0f;
  const ad::Matrix<float> straight = run(20, nullptr, nullptr, start);
  optim::Adam<float>::State half;
  const ad::Matrix<float> middle = run(8, nullptr, &half, start);
  CHECK(half.t == 8);
  CHECK(run(12, &half, nullptr, middle) == straight);
  optim::Adam<float>::State wrong = half;
  wrong.m[0].resize(3, 1);
  ad::Parameter<float> p("p", start);
  optim::Adam<float> adam({&p}, optim::AdamOptions{});
  CHECK_THROWS_AS(adam.set_state(wrong), InputError);
}
