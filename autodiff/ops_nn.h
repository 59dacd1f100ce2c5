// Ops specific to neural networks: layer normalisation and dropout.
#pragma once

#include "autodiff/tape.h"
#include "common/rng.h"

namespace pm::ad {

// Normalises each row over its columns: (a - mean) / sqrt(var + eps), var the biased variance.
// No affine part: scale and shift are separate (row-broadcast) ops in the layer.
template <class T> Tensor<T> layer_norm(const Tensor<T>& a, T eps = T(1e-5));

enum class Mode { train, eval };

// Train: zeroes each element with probability p and scales the rest by 1 / (1 - p), drawing
// the mask from `rng`. Eval (or p == 0): returns `a` itself.
template <class T> Tensor<T> dropout(const Tensor<T>& a, double p, Mode mode, Rng& rng);

}  // namespace pm::ad
