// Reductions. Sums use a fixed chunking, so results are bit-identical for any thread count.
// An empty tensor sums to 0; its mean is 0 (not NaN), with a zero gradient.
#pragma once

#include "autodiff/tape.h"

namespace pm::ad {

template <class T> Tensor<T> sum(const Tensor<T>& a);       // 1 x 1
template <class T> Tensor<T> mean(const Tensor<T>& a);      // 1 x 1
template <class T> Tensor<T> row_sum(const Tensor<T>& a);   // R x 1: each row summed over its columns
template <class T> Tensor<T> row_mean(const Tensor<T>& a);  // R x 1
template <class T> Tensor<T> col_sum(const Tensor<T>& a);   // 1 x C: each column summed over the rows
template <class T> Tensor<T> col_mean(const Tensor<T>& a);  // 1 x C

}  // namespace pm::ad
