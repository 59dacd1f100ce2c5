// Activations of the layers, chosen by enum (no string options). Dropout is ad::dropout itself,
// applied by the layers that take a dropout probability.
#pragma once

#include "autodiff/autodiff.h"

namespace pm::nn {

enum class Activation { none, relu, leaky_relu, gelu };

// leaky_relu uses slope 0.2, as DGCNN does.
template <class T>
ad::Tensor<T> activate(const ad::Tensor<T>& x, Activation a) {
  switch (a) {
    case Activation::none: return x;
    case Activation::relu: return ad::relu(x);
    case Activation::leaky_relu: return ad::leaky_relu(x, T(0.2));
    case Activation::gelu: return ad::gelu(x);
  }
  return x;
}

// Nondecreasing activations commute with a maximum: max_j act(z_j) = act(max_j z_j).
inline bool is_monotone(Activation a) { return a != Activation::gelu; }

}  // namespace pm::nn
