// Row-wise vector ops: each row of an R x C tensor is one vector (3-vectors for geometry).
#pragma once

#include "autodiff/tape.h"

namespace pm::ad {

template <class T> Tensor<T> row_dot(const Tensor<T>& a, const Tensor<T>& b);  // R x 1
// Euclidean norm of each row, R x 1; the gradient at a zero row is 0 (the kink).
template <class T> Tensor<T> row_norm(const Tensor<T>& a);
// a_r / max(|a_r|, eps); rows shorter than eps are scaled by 1/eps (gradient of that branch).
template <class T> Tensor<T> normalize_rows(const Tensor<T>& a, T eps = T(1e-12));
// Cross product of the 3-vectors in each row: R x 3.
template <class T> Tensor<T> cross_rows(const Tensor<T>& a, const Tensor<T>& b);

}  // namespace pm::ad
