// Softmax along each row of an R x C tensor (the attention weights of R queries over C keys).
// ad::segment_softmax normalises columns over row segments, which makes attention read its
// scores with a stride of #queries; this op reads each row contiguously. Each row sums to 1; a
// tensor with 0 columns is returned as is.
#pragma once

#include "autodiff/tape.h"

namespace pm::nn {

template <class T> ad::Tensor<T> row_softmax(const ad::Tensor<T>& a);

}  // namespace pm::nn
