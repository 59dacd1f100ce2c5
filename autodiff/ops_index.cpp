#include "autodiff/ops_index.h"

#include <cmath>
#include <limits>

#include "autodiff/kernels.h"

namespace pm::ad {

namespace {

void check_indices(const char* op, IndexSpan index, Index range) {
  for (std::size_t i = 0; i < index.size(); ++i)
    if (index[i] < 0 || index[i] >= range)
      throw_shape_error(op, "index " + std::to_string(index[i]) + " at position " + std::to_string(i) +
                                " outside [0, " + std::to_string(range) + ")");
}

// Groups positions by target: the positions i with index[i] == g are
// order[offsets[g] .. offsets[g+1]), ascending (counting sort, stable).
void group_by_target(IndexSpan index, Index num_targets, std::vector<int>& offsets, std::vector<int>& order) {
  offsets.assign(static_cast<std::size_t>(num_targets) + 1, 0);
  for (int g : index) ++offsets[static_cast<std::size_t>(g) + 1];
  for (Index g = 0; g < num_targets; ++g) offsets[g + 1] += offsets[g];
  order.resize(index.size());
  std::vector<int> cursor(offsets.begin(), offsets.end() - 1);
  for (std::size_t i = 0; i < index.size(); ++i) order[static_cast<std::size_t>(cursor[index[i]]++)] = static_cast<int>(i);
}

// out.row(g) += sum of src.row(i) over index[i] == g, in increasing i; parallel over targets.
template <class T>
void scatter_add(Tape<T>& t, const Matrix<T>& src, IndexSpan index, Matrix<T>& out) {
  const Index cols = src.cols();
  if (index.size() * static_cast<std::size_t>(std::max<Index>(cols, 1)) < static_cast<std::size_t>(detail::element_grain)) {
    for (std::size_t i = 0; i < index.size(); ++i) out.row(index[i]) += src.row(static_cast<Index>(i));
    return;
  }
  std::vector<int>& offsets = t.scratch_ints(0);
  std::vector<int>& order = t.scratch_ints(1);
  group_by_target(index, out.rows(), offsets, order);
  detail::for_row_blocks(out.rows(), cols, [&](std::ptrdiff_t g0, std::ptrdiff_t g1) {
    for (Index g = g0; g < g1; ++g)
      for (int k = offsets[g]; k < offsets[g + 1]; ++k) out.row(g) += src.row(order[k]);
  });
}

// out.row(i) += src.row(index[i]); parallel over i.
template <class T>
void gather_add(const Matrix<T>& src, IndexSpan index, Matrix<T>& out) {
  detail::for_row_blocks(static_cast<Index>(index.size()), src.cols(), [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (Index i = b; i < e; ++i) out.row(i) += src.row(index[i]);
  });
}

}  // namespace

// d gather(a)[i] = da[index[i]]  ->  ga[index[i]] += g[i]  (a scatter-add)
template <class T> Tensor<T> gather_rows(const Tensor<T>& a, IndexSpan index) {
  check_indices("gather_rows", index, a.rows());
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("gather_rows", {a}, static_cast<Index>(index.size()), a.cols());
  n.value.setZero();
  gather_add(t.value(a), index, n.value);
  t.store_ints(n, 0, index);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) { scatter_add(t, n.grad, t.ints(n, 0), t.grad(n.in[0])); });
}

// d scatter(a)[index[i]] += da[i]  ->  ga[i] += g[index[i]]  (a gather)
template <class T> Tensor<T> scatter_add_rows(const Tensor<T>& a, IndexSpan index, Index num_rows) {
  if (static_cast<Index>(index.size()) != a.rows())
    throw_shape_error("scatter_add_rows", std::to_string(index.size()) + " indices for " + a.shape());
  check_indices("scatter_add_rows", index, num_rows);
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("scatter_add_rows", {a}, num_rows, a.cols());
  n.value.setZero();
  scatter_add(t, t.value(a), index, n.value);
  t.store_ints(n, 0, index);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) { gather_add(n.grad, t.ints(n, 0), t.grad(n.in[0])); });
}

template <class T> Tensor<T> segment_sum(const Tensor<T>& a, IndexSpan segment, Index num_segments) {
  if (static_cast<Index>(segment.size()) != a.rows())
    throw_shape_error("segment_sum", std::to_string(segment.size()) + " segment ids for " + a.shape());
  return scatter_add_rows(a, segment, num_segments);
}

// mean = sum / count, with a constant per-segment factor (0 for an empty segment)
template <class T> Tensor<T> segment_mean(const Tensor<T>& a, IndexSpan segment, Index num_segments) {
  Tensor<T> total = segment_sum(a, segment, num_segments);
  Tape<T>& t = a.tape();
  Matrix<T> inverse_count = Matrix<T>::Zero(num_segments, 1);
  for (int s : segment) inverse_count(s, 0) += 1;
  for (Index s = 0; s < num_segments; ++s) inverse_count(s, 0) = inverse_count(s, 0) > 0 ? 1 / inverse_count(s, 0) : 0;
  Tensor<T> factor = t.constant(inverse_count);
  Node<T>& n = t.push("segment_mean", {total, factor}, num_segments, a.cols());
  n.value = t.value(total).array().colwise() * t.value(factor).col(0).array();
  // d(sum * w) = w d sum
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    t.grad(n.in[0]).array() += n.grad.array().colwise() * t.value(n.in[1]).col(0).array();
  });
}

// The argmax row of each (segment, column) is kept in int slot 1 (-1 for an empty segment);
// d max = da[argmax]
template <class T> Tensor<T> segment_max(const Tensor<T>& a, IndexSpan segment, Index num_segments) {
  if (static_cast<Index>(segment.size()) != a.rows())
    throw_shape_error("segment_max", std::to_string(segment.size()) + " segment ids for " + a.shape());
  check_indices("segment_max", segment, num_segments);
  Tape<T>& t = a.tape();
  const Matrix<T>& x = t.value(a);
  const Index cols = x.cols();
  Node<T>& n = t.push("segment_max", {a}, num_segments, cols);
  std::vector<int>& offsets = t.scratch_ints(0);
  std::vector<int>& order = t.scratch_ints(1);
  group_by_target(segment, num_segments, offsets, order);
  std::vector<int> argmax(static_cast<std::size_t>(num_segments * cols), -1);
  detail::for_row_blocks(num_segments, cols, [&](std::ptrdiff_t s0, std::ptrdiff_t s1) {
    for (Index s = s0; s < s1; ++s) {
      int* am = argmax.data() + s * cols;
      for (Index c = 0; c < cols; ++c) {
        T best = -std::numeric_limits<T>::infinity();
        for (int k = offsets[s]; k < offsets[s + 1]; ++k) {
          const int r = order[k];
          if (am[c] < 0 || x(r, c) > best) best = x(r, c), am[c] = r;
        }
        n.value(s, c) = am[c] < 0 ? T(0) : best;
      }
    }
  });
  t.store_ints(n, 1, argmax);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    auto am = t.ints(n, 1);
    Matrix<T>& g = t.grad(n.in[0]);
    const Index cols = n.value.cols();
    for (Index s = 0; s < n.value.rows(); ++s)
      for (Index c = 0; c < cols; ++c)
        if (const int r = am[static_cast<std::size_t>(s * cols + c)]; r >= 0) g(r, c) += n.grad(s, c);
  });
}

// y = exp(a - max) / sum exp(a - max) within each segment and column;
// dy -> ga = y * (g - sum_segment(g * y))
template <class T> Tensor<T> segment_softmax(const Tensor<T>& a, IndexSpan segment, Index num_segments) {
  if (static_cast<Index>(segment.size()) != a.rows())
    throw_shape_error("segment_softmax", std::to_string(segment.size()) + " segment ids for " + a.shape());
  check_indices("segment_softmax", segment, num_segments);
  Tape<T>& t = a.tape();
  const Matrix<T>& x = t.value(a);
  const Index cols = x.cols();
  Node<T>& n = t.push("segment_softmax", {a}, x.rows(), cols);
  std::vector<int>& offsets = t.scratch_ints(0);
  std::vector<int>& order = t.scratch_ints(1);
  group_by_target(segment, num_segments, offsets, order);
  detail::for_row_blocks(num_segments, cols, [&](std::ptrdiff_t s0, std::ptrdiff_t s1) {
    for (Index s = s0; s < s1; ++s)
      for (Index c = 0; c < cols; ++c) {
        T m = -std::numeric_limits<T>::infinity();
        for (int k = offsets[s]; k < offsets[s + 1]; ++k) m = std::max(m, x(order[k], c));
        T z = 0;
        for (int k = offsets[s]; k < offsets[s + 1]; ++k) z += (n.value(order[k], c) = std::exp(x(order[k], c) - m));
        for (int k = offsets[s]; k < offsets[s + 1]; ++k) n.value(order[k], c) /= z;
      }
  });
  t.store_ints(n, 0, segment);
  n.p[0] = static_cast<double>(num_segments);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    auto seg = t.ints(n, 0);
    Matrix<T>& dot = t.scratch();
    dot.setZero(static_cast<Index>(n.p[0]), n.value.cols());
    for (Index r = 0; r < n.value.rows(); ++r) dot.row(seg[r]) += n.grad.row(r).cwiseProduct(n.value.row(r));
    Matrix<T>& g = t.grad(n.in[0]);
    detail::for_row_blocks(n.value.rows(), n.value.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r)
        g.row(r).array() += n.value.row(r).array() * (n.grad.row(r) - dot.row(seg[r])).array();
    });
  });
}

#define PM_INSTANTIATE(T)                                                    \
  template Tensor<T> gather_rows(const Tensor<T>&, IndexSpan);               \
  template Tensor<T> scatter_add_rows(const Tensor<T>&, IndexSpan, Index);   \
  template Tensor<T> segment_sum(const Tensor<T>&, IndexSpan, Index);        \
  template Tensor<T> segment_mean(const Tensor<T>&, IndexSpan, Index);       \
  template Tensor<T> segment_max(const Tensor<T>&, IndexSpan, Index);        \
  template Tensor<T> segment_softmax(const Tensor<T>&, IndexSpan, Index);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::ad
