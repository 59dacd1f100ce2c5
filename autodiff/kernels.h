// Internal helpers shared by the op files: parallel element loops, broadcasting, and the one
// place where a broadcast gradient is reduced back to its operand's shape (STYLE.md habit 2).
#pragma once

#include "autodiff/tape.h"
#include "common/parallel.h"

namespace pm::ad::detail {

// Elements per parallel chunk; smaller tensors run serially on the caller's thread.
constexpr std::ptrdiff_t element_grain = 1 << 15;
// Rows per parallel chunk for row-wise kernels is chosen so a chunk holds ~element_grain values.
inline std::ptrdiff_t row_grain(Index cols) { return std::max<std::ptrdiff_t>(1, element_grain / std::max<Index>(cols, 1)); }

// fn(i) for i in [0, n), in parallel chunks.
template <class F>
void for_each_element(Index n, F&& fn) {
  pm::parallel_for(n, element_grain, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t i = b; i < e; ++i) fn(i);
  });
}

// fn(begin_row, end_row) over the rows of a rows x cols tensor.
template <class F>
void for_row_blocks(Index rows, Index cols, F&& fn) {
  pm::parallel_for(rows, row_grain(cols), std::forward<F>(fn));
}

// How an operand maps onto the output of a broadcasting binary op.
struct Broadcast {
  Index rows, cols;            // output shape
  Index a_row_step, a_col_step;  // 0 where a is broadcast along that axis, else 1
  Index b_row_step, b_col_step;
};

// Shape rule: each axis equal, or 1 in one operand. Throws ShapeError naming the op otherwise.
Broadcast broadcast_shapes(const char* op, Index ar, Index ac, Index br, Index bc);

// out(i,j) = f(a(i*ars, j*acs), b(i*brs, j*bcs)) over the output shape.
template <class T, class F>
void broadcast_apply(const Broadcast& s, const Matrix<T>& a, const Matrix<T>& b, Matrix<T>& out, F f) {
  const Index ac = a.cols(), bc = b.cols();
  for_row_blocks(s.rows, s.cols, [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index i = r0; i < r1; ++i) {
      const T* ar = a.data() + i * s.a_row_step * ac;
      const T* br = b.data() + i * s.b_row_step * bc;
      T* o = out.data() + i * s.cols;
      if (s.a_col_step && s.b_col_step)
        for (Index j = 0; j < s.cols; ++j) o[j] = f(ar[j], br[j]);
      else if (s.a_col_step)
        for (Index j = 0; j < s.cols; ++j) o[j] = f(ar[j], br[0]);
      else if (s.b_col_step)
        for (Index j = 0; j < s.cols; ++j) o[j] = f(ar[0], br[j]);
      else
        for (Index j = 0; j < s.cols; ++j) o[j] = f(ar[0], br[0]);
    }
  });
}

// g_in(reduced i, reduced j) += local(i, j) over the output shape, where local(i, j) is
// df(a_ij, b_ij, out_ij, g_ij): the chain rule through a broadcast sums over the broadcast axes.
// Full-shape operands are updated in parallel; broadcast ones serially (fixed order).
template <class T, class F>
void accumulate_broadcast(const Broadcast& s, Matrix<T>& g_in, bool is_a, const Matrix<T>& a, const Matrix<T>& b,
                          const Matrix<T>& out, const Matrix<T>& g, F df) {
  const Index ac = a.cols(), bc = b.cols();
  const Index in_row_step = is_a ? s.a_row_step : s.b_row_step;
  const Index in_col_step = is_a ? s.a_col_step : s.b_col_step;
  const Index gic = g_in.cols();
  auto rows_kernel = [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index i = r0; i < r1; ++i) {
      const T* ar = a.data() + i * s.a_row_step * ac;
      const T* br = b.data() + i * s.b_row_step * bc;
      const T* orow = out.data() + i * s.cols;
      const T* grow = g.data() + i * s.cols;
      T* gi = g_in.data() + i * in_row_step * gic;
      for (Index j = 0; j < s.cols; ++j)
        gi[j * in_col_step] += df(ar[j * s.a_col_step], br[j * s.b_col_step], orow[j], grow[j]);
    }
  };
  if (in_row_step)
    for_row_blocks(s.rows, s.cols, rows_kernel);
  else
    rows_kernel(0, s.rows);
}

// Sum of all elements with a fixed chunking (bit-identical for any thread count).
template <class T>
T deterministic_sum(const T* data, Index n);

}  // namespace pm::ad::detail
