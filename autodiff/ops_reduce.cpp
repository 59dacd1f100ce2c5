#include "autodiff/ops_reduce.h"

#include "autodiff/kernels.h"

namespace pm::ad {

namespace {

// s * sum(a) with s = 1 or 1/n; d(s sum a) = s da
template <class T>
Tensor<T> scaled_sum(const char* op, const Tensor<T>& a, bool average) {
  Tape<T>& t = a.tape();
  Node<T>& n = t.push(op, {a}, 1, 1);
  const Index size = t.value(a).size();
  n.p[0] = average ? (size > 0 ? 1.0 / static_cast<double>(size) : 0.0) : 1.0;
  n.value(0, 0) = detail::deterministic_sum(t.value(a).data(), size) * static_cast<T>(n.p[0]);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    t.grad(n.in[0]).array() += n.grad(0, 0) * static_cast<T>(n.p[0]);
  });
}

// Row r of the result is s * sum_j a(r, j); d/da(r, j) = s
template <class T>
Tensor<T> scaled_row_sum(const char* op, const Tensor<T>& a, bool average) {
  Tape<T>& t = a.tape();
  const Matrix<T>& x = t.value(a);
  Node<T>& n = t.push(op, {a}, x.rows(), 1);
  n.p[0] = average ? (x.cols() > 0 ? 1.0 / static_cast<double>(x.cols()) : 0.0) : 1.0;
  const T s = static_cast<T>(n.p[0]);
  detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index r = r0; r < r1; ++r) n.value(r, 0) = x.row(r).sum() * s;
  });
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    Matrix<T>& g = t.grad(n.in[0]);
    const T s = static_cast<T>(n.p[0]);
    detail::for_row_blocks(g.rows(), g.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r) g.row(r).array() += n.grad(r, 0) * s;
    });
  });
}

// Column c of the result is s * sum_i a(i, c); d/da(i, c) = s. Rows are added in order.
template <class T>
Tensor<T> scaled_col_sum(const char* op, const Tensor<T>& a, bool average) {
  Tape<T>& t = a.tape();
  const Matrix<T>& x = t.value(a);
  Node<T>& n = t.push(op, {a}, 1, x.cols());
  n.p[0] = average ? (x.rows() > 0 ? 1.0 / static_cast<double>(x.rows()) : 0.0) : 1.0;
  n.value.setZero();
  for (Index r = 0; r < x.rows(); ++r) n.value += x.row(r);
  n.value *= static_cast<T>(n.p[0]);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    Matrix<T>& g = t.grad(n.in[0]);
    const T s = static_cast<T>(n.p[0]);
    detail::for_row_blocks(g.rows(), g.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r) g.row(r) += n.grad * s;
    });
  });
}

}  // namespace

template <class T> Tensor<T> sum(const Tensor<T>& a) { return scaled_sum("sum", a, false); }
template <class T> Tensor<T> mean(const Tensor<T>& a) { return scaled_sum("mean", a, true); }
template <class T> Tensor<T> row_sum(const Tensor<T>& a) { return scaled_row_sum("row_sum", a, false); }
template <class T> Tensor<T> row_mean(const Tensor<T>& a) { return scaled_row_sum("row_mean", a, true); }
template <class T> Tensor<T> col_sum(const Tensor<T>& a) { return scaled_col_sum("col_sum", a, false); }
template <class T> Tensor<T> col_mean(const Tensor<T>& a) { return scaled_col_sum("col_mean", a, true); }

#define PM_INSTANTIATE(T)                         \
  template Tensor<T> sum(const Tensor<T>&);       \
  template Tensor<T> mean(const Tensor<T>&);      \
  template Tensor<T> row_sum(const Tensor<T>&);   \
  template Tensor<T> row_mean(const Tensor<T>&);  \
  template Tensor<T> col_sum(const Tensor<T>&);   \
  template Tensor<T> col_mean(const Tensor<T>&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::ad
