#include "autodiff/ops_matrix.h"

#include "autodiff/kernels.h"

namespace pm::ad {

// C = op_a(A) op_b(B):  dA from dC op_b(B)^T (transposed back when op_a is), dB likewise.
template <class T> Tensor<T> matmul(const Tensor<T>& a, const Tensor<T>& b, Op op_a, Op op_b) {
  Tape<T>& t = a.tape();
  t.check_same(b, "matmul");
  const Index m = op_a == Op::none ? a.rows() : a.cols();
  const Index ka = op_a == Op::none ? a.cols() : a.rows();
  const Index kb = op_b == Op::none ? b.rows() : b.cols();
  const Index n_cols = op_b == Op::none ? b.cols() : b.rows();
  if (ka != kb)
    throw_shape_error("matmul", "inner dimensions differ: " + a.shape() + (op_a == Op::none ? "" : "^T") + " times " +
                                    b.shape() + (op_b == Op::none ? "" : "^T"));
  Node<T>& n = t.push("matmul", {a, b}, m, n_cols);
  n.p = {static_cast<double>(op_a == Op::transpose), static_cast<double>(op_b == Op::transpose), 0};
  n.value.setZero();
  gemm_accumulate(n.value, t.value(a), op_a, t.value(b), op_b);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Op op_a = n.p[0] != 0 ? Op::transpose : Op::none;
    const Op op_b = n.p[1] != 0 ? Op::transpose : Op::none;
    const Matrix<T>& A = t.value(n.in[0]);
    const Matrix<T>& B = t.value(n.in[1]);
    const Op flip_b = op_b == Op::none ? Op::transpose : Op::none;
    const Op flip_a = op_a == Op::none ? Op::transpose : Op::none;
    if (Matrix<T>* gA = t.grad_if(n.in[0])) {
      if (op_a == Op::none) gemm_accumulate(*gA, n.grad, Op::none, B, flip_b);  // dA = dC op(B)^T
      else gemm_accumulate(*gA, B, op_b, n.grad, Op::transpose);                // dA = op(B) dC^T
    }
    if (Matrix<T>* gB = t.grad_if(n.in[1])) {
      if (op_b == Op::none) gemm_accumulate(*gB, A, flip_a, n.grad, Op::none);  // dB = op(A)^T dC
      else gemm_accumulate(*gB, n.grad, Op::transpose, A, op_a);                // dB = dC^T op(A)
    }
  });
}

// d(a^T) = (da)^T
template <class T> Tensor<T> transpose(const Tensor<T>& a) {
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("transpose", {a}, a.cols(), a.rows());
  n.value = t.value(a).transpose();
  return t.record(n, [](Tape<T>& t, const Node<T>& n) { t.grad(n.in[0]) += n.grad.transpose(); });
}

namespace {

// Concatenation along rows (axis 0) or columns (axis 1); input ids live in int slot 0.
template <class T>
Tensor<T> concat(const char* op, const std::vector<Tensor<T>>& parts, int axis) {
  if (parts.empty()) throw_shape_error(op, "nothing to concatenate");
  Tape<T>& t = parts.front().tape();
  Index rows = 0, cols = 0;
  for (const auto& p : parts) {
    t.check_same(p, op);
    const Index along = axis == 0 ? p.cols() : p.rows();
    const Index first = axis == 0 ? parts.front().cols() : parts.front().rows();
    if (along != first)
      throw_shape_error(op, "part " + p.shape() + " does not match first part " + parts.front().shape());
    if (axis == 0) rows += p.rows(), cols = p.cols();
    else cols += p.cols(), rows = p.rows();
  }
  Node<T>& n = t.push(op, std::span<const Tensor<T>>(parts.data(), parts.size()), rows, cols);
  n.p[0] = axis;
  std::vector<int>& ids = t.scratch_ints(0);
  ids.clear();
  Index offset = 0;
  for (const auto& p : parts) {
    ids.push_back(p.id());
    if (axis == 0) n.value.middleRows(offset, p.rows()) = t.value(p), offset += p.rows();
    else n.value.middleCols(offset, p.cols()) = t.value(p), offset += p.cols();
  }
  t.store_ints(n, 0, ids);
  // d concat(parts) = the matching block of the output gradient for each part
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    Index offset = 0;
    for (int id : t.ints(n, 0)) {
      const Matrix<T>& v = t.value(id);
      const Index len = n.p[0] == 0 ? v.rows() : v.cols();
      if (Matrix<T>* g = t.grad_if(id)) {
        if (n.p[0] == 0) *g += n.grad.middleRows(offset, len);
        else *g += n.grad.middleCols(offset, len);
      }
      offset += len;
    }
  });
}

}  // namespace

template <class T> Tensor<T> concat_rows(const std::vector<Tensor<T>>& parts) { return concat("concat_rows", parts, 0); }
template <class T> Tensor<T> concat_cols(const std::vector<Tensor<T>>& parts) { return concat("concat_cols", parts, 1); }

// d slice(a) = the output gradient placed back at the slice
template <class T> Tensor<T> slice_rows(const Tensor<T>& a, Index begin, Index count) {
  if (begin < 0 || count < 0 || begin + count > a.rows())
    throw_shape_error("slice_rows", "rows [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
                                        ") outside " + a.shape());
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("slice_rows", {a}, count, a.cols());
  n.p[0] = static_cast<double>(begin);
  n.value = t.value(a).middleRows(begin, count);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    t.grad(n.in[0]).middleRows(static_cast<Index>(n.p[0]), n.value.rows()) += n.grad;
  });
}

template <class T> Tensor<T> slice_cols(const Tensor<T>& a, Index begin, Index count) {
  if (begin < 0 || count < 0 || begin + count > a.cols())
    throw_shape_error("slice_cols", "columns [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
                                        ") outside " + a.shape());
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("slice_cols", {a}, a.rows(), count);
  n.p[0] = static_cast<double>(begin);
  n.value = t.value(a).middleCols(begin, count);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    t.grad(n.in[0]).middleCols(static_cast<Index>(n.p[0]), n.value.cols()) += n.grad;
  });
}

#define PM_INSTANTIATE(T)                                                   \
  template Tensor<T> matmul(const Tensor<T>&, const Tensor<T>&, Op, Op);    \
  template Tensor<T> transpose(const Tensor<T>&);                           \
  template Tensor<T> concat_rows(const std::vector<Tensor<T>>&);            \
  template Tensor<T> concat_cols(const std::vector<Tensor<T>>&);            \
  template Tensor<T> slice_rows(const Tensor<T>&, Index, Index);            \
  template Tensor<T> slice_cols(const Tensor<T>&, Index, Index);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::ad
