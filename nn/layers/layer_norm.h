// Layer normalisation with a learned per-channel gain and shift: y = g * ln(x) + b, x #N x C.
//
// Chosen over BatchNorm: a batch is 8 organs but tens of thousands of rows (points, vertices)
// whose statistics differ between samples and between train and eval; normalising each row
// needs no running statistics, behaves the same for a batch of 1 at inference, and keeps each
// sample independent of the others in the batch (so the point branch stays per-cloud).
// Initialisation: g = 1, b = 0. Parameters "<name>.gain", "<name>.shift".
#pragma once

#include <string>
#include <vector>

#include "autodiff/autodiff.h"

namespace pm::nn {

template <class T>
class LayerNorm {
public:
  LayerNorm() = default;
  LayerNorm(const std::string& name, int channels, T eps = T(1e-5));

  ad::Tensor<T> forward(const ad::Tensor<T>& x);
  std::vector<ad::Parameter<T>*> parameters() { return {&gain_, &shift_}; }

private:
  ad::Parameter<T> gain_, shift_;
  T eps_ = T(1e-5);
};

}  // namespace pm::nn
