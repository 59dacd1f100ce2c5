// Matrix products and structural ops (transpose, concatenation, slicing).
#pragma once

#include <vector>

#include "autodiff/gemm.h"
#include "autodiff/tape.h"

namespace pm::ad {

// op(a) op(b); a: m x k (or k x m when transposed), b: k x n (or n x k).
template <class T> Tensor<T> matmul(const Tensor<T>& a, const Tensor<T>& b, Op op_a = Op::none, Op op_b = Op::none);
template <class T> Tensor<T> transpose(const Tensor<T>& a);

// Stacks tensors with equal column counts vertically (rows) or equal row counts horizontally.
template <class T> Tensor<T> concat_rows(const std::vector<Tensor<T>>& parts);
template <class T> Tensor<T> concat_cols(const std::vector<Tensor<T>>& parts);

// Rows [begin, begin + count) or columns [begin, begin + count).
template <class T> Tensor<T> slice_rows(const Tensor<T>& a, Index begin, Index count);
template <class T> Tensor<T> slice_cols(const Tensor<T>& a, Index begin, Index count);

}  // namespace pm::ad
