// C += op(A) op(B) on Eigen's GEMM kernel, split over row blocks of C with TBB.
// The row partition depends only on the shapes, so results are bit-identical for any thread count.
#pragma once

#include "autodiff/tensor.h"

namespace pm::ad {

enum class Op { none, transpose };

// C must already have the shape rows(op(A)) x cols(op(B)). Shapes are the caller's to check.
template <class T>
void gemm_accumulate(Matrix<T>& C, const Matrix<T>& A, Op op_a, const Matrix<T>& B, Op op_b);

}  // namespace pm::ad
