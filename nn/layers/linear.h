// Linear layer y = x W + b on row vectors: x #N x in, W in x out, b 1 x out, y #N x out.
//
// Initialisation (documented per layer, deterministic from the caller's Rng):
//   W ~ U(-s / sqrt(in), s / sqrt(in)) with s = init_scale (1 by default, PyTorch's bound), b = 0.
// A small init_scale (e.g. 0.01) makes a head start near a zero output.
// Parameters are named "<name>.weight" and "<name>.bias". The layer owns them; parameters()
// points into the layer, so the layer must not move while an optimiser holds those pointers.
#pragma once

#include <string>
#include <vector>

#include "autodiff/autodiff.h"
#include "common/rng.h"

namespace pm::nn {

template <class T>
class Linear {
public:
  struct Options {
    bool bias = true;
    double init_scale = 1.0;
  };

  Linear() = default;
  Linear(const std::string& name, int in, int out, Rng& rng, Options options);
  Linear(const std::string& name, int in, int out, Rng& rng) : Linear(name, in, out, rng, Options{}) {}

  ad::Tensor<T> forward(const ad::Tensor<T>& x);
  std::vector<ad::Parameter<T>*> parameters();

  int in() const { return static_cast<int>(weight_.value.rows()); }
  int out() const { return static_cast<int>(weight_.value.cols()); }
  ad::Parameter<T>& weight() { return weight_; }
  ad::Parameter<T>& bias() { return bias_; }
  bool has_bias() const { return has_bias_; }

private:
  ad::Parameter<T> weight_, bias_;
  bool has_bias_ = true;
};

}  // namespace pm::nn
