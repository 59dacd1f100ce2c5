// Trains a small MLP on a 1-D regression with the autodiff engine alone (no nn/, no optim/):
// y = sin(2x) + 0.3x on [-2, 2], 2 -> 32 -> 32 -> 1 tanh network, full-batch SGD with momentum.
//
// Usage: example_mlp_regression [steps]   Prints the loss every 200 steps and, last, "final_mse V".
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "autodiff/autodiff.h"
#include "common/rng.h"

namespace ad = pm::ad;
using M = ad::Matrix<float>;

namespace {

// Weights ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)) like a linear layer's default; biases zero.
ad::Parameter<float> weight(const char* name, int in, int out, pm::Rng& rng) {
  M w(in, out);
  const double bound = 1.0 / std::sqrt(static_cast<double>(in));
  for (int i = 0; i < w.size(); ++i) w.data()[i] = static_cast<float>(rng.uniform(-bound, bound));
  return {name, w};
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 2000;
  pm::Rng rng(2024);
  const int n = 256;
  M x(n, 1), y(n, 1);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = -2.0f + 4.0f * static_cast<float>(i) / (n - 1);
    y(i, 0) = std::sin(2.0f * x(i, 0)) + 0.3f * x(i, 0);
  }
  std::vector<ad::Parameter<float>> params;
  params.push_back(weight("w1", 1, 32, rng));
  params.emplace_back("b1", M::Zero(1, 32));
  params.push_back(weight("w2", 32, 32, rng));
  params.emplace_back("b2", M::Zero(1, 32));
  params.push_back(weight("w3", 32, 1, rng));
  params.emplace_back("b3", M::Zero(1, 1));
  std::vector<M> velocity;
  for (auto& p : params) velocity.push_back(M::Zero(p.value.rows(), p.value.cols()));

  ad::Tape<float> tape;
  const float lr = 0.05f, momentum = 0.9f;
  float loss_value = 0;
  for (int step = 0; step < steps; ++step) {
    tape.clear();
    auto in = tape.constant(x);
    auto h1 = ad::tanh(ad::matmul(in, tape.leaf(params[0])) + tape.leaf(params[1]));
    auto h2 = ad::tanh(ad::matmul(h1, tape.leaf(params[2])) + tape.leaf(params[3]));
    auto pred = ad::matmul(h2, tape.leaf(params[4])) + tape.leaf(params[5]);
    auto loss = ad::mean(ad::square(pred - tape.constant(y)));
    for (auto& p : params) p.zero_grad();
    tape.backward(loss);
    loss_value = loss.item();
    for (std::size_t k = 0; k < params.size(); ++k) {
      velocity[k] = momentum * velocity[k] - lr * params[k].grad;
      params[k].value += velocity[k];
    }
    if (step % 200 == 0) std::printf("step %5d  mse %.6f\n", step, loss_value);
  }
  std::printf("final_mse %.6g\n", loss_value);
  return std::isfinite(loss_value) ? 0 : 1;
}
