// The stage-1 loss of the paper (eq. 3, METHOD.md §4): predicted against target displacements of
// the template's vertices,
//
//   L = mean_{i,c} |d_hat_ic - d_ic| + mean_{i,c} (d_hat_ic - d_ic)^2
//
// where both means run over all #V x 3 coordinate entries (i a vertex, c = x, y, z), i.e.
// PyTorch's L1Loss + MSELoss with their default "mean" reduction. For a batch the same means run
// over every entry of the batch, which equals the mean of the per-sample losses when the samples
// have the same template (training runs one sample per tape and weights each by 1 / B).
//
//   d_hat  #V x 3 on the tape (the network's output)
//   d      #V x 3, usually a constant (the pseudo-label minus the template)
// The gradient of |.| at 0 is 0 (ad::abs). Throws ad::ShapeError on shapes that differ or on
// empty tensors.
#pragma once

#include "autodiff/autodiff.h"

namespace pm::optim {

template <class T>
ad::Tensor<T> displacement_loss(const ad::Tensor<T>& d_hat, const ad::Tensor<T>& d);

}  // namespace pm::optim
