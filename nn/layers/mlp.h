// Multi-layer perceptron on rows: Linear -> [LayerNorm] -> activation -> [dropout] per hidden
// layer; the last layer is Linear only. widths = {in, h1, ..., out}, at least 2 entries.
// Initialisation: each Linear as in linear.h; the last one scaled by last_init_scale.
// Parameters "<name>.<k>.weight|bias" and "<name>.<k>.norm.gain|shift" for layer k.
#pragma once

#include <string>
#include <vector>

#include "common/rng.h"
#include "nn/layers/activation.h"
#include "nn/layers/layer_norm.h"
#include "nn/layers/linear.h"

namespace pm::nn {

enum class Normalization { none, layer_norm };

template <class T>
class Mlp {
public:
  struct Options {
    Activation activation = Activation::leaky_relu;
    Normalization normalization = Normalization::layer_norm;
    double dropout = 0.0;  // on hidden layers, in Mode::train only
    double last_init_scale = 1.0;
  };

  Mlp() = default;
  Mlp(const std::string& name, const std::vector<int>& widths, Rng& rng, Options options);

  // rng is needed only for dropout > 0 in Mode::train.
  ad::Tensor<T> forward(const ad::Tensor<T>& x, ad::Mode mode = ad::Mode::eval, Rng* rng = nullptr);
  std::vector<ad::Parameter<T>*> parameters();

private:
  Options options_;
  std::vector<Linear<T>> layers_;
  std::vector<LayerNorm<T>> norms_;
};

}  // namespace pm::nn
