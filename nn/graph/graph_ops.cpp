#include "nn/graph/graph_ops.h"

#include <limits>
#include <string>

#include "common/parallel.h"

namespace pm::nn {

namespace {

constexpr std::ptrdiff_t grain_values = 1 << 15;
std::ptrdiff_t row_grain(ad::Index cols) { return std::max<std::ptrdiff_t>(1, grain_values / std::max<ad::Index>(cols, 1)); }

template <class T>
void check_rows(const char* op, const ad::Tensor<T>& x, const Graph& g) {
  if (x.rows() != g.num_sources)
    ad::throw_shape_error(op, "input " + x.shape() + " but the graph has " + std::to_string(g.num_sources) + " sources");
}

}  // namespace

// The argmax source row of each (node, column) is kept in int slot 0 (-1 without neighbours);
// d max_j x[j] = dx[argmax]
template <class T> ad::Tensor<T> neighbor_max(const ad::Tensor<T>& x, const Graph& g) {
  check_rows("neighbor_max", x, g);
  ad::Tape<T>& t = x.tape();
  const ad::Matrix<T>& X = t.value(x);
  const ad::Index cols = X.cols();
  ad::Node<T>& n = t.push("neighbor_max", {x}, g.num_nodes, cols);
  std::vector<int>& argmax = t.scratch_ints(0);
  argmax.assign(static_cast<std::size_t>(g.num_nodes * cols), -1);
  pm::parallel_for(g.num_nodes, row_grain(cols), [&](std::ptrdiff_t i0, std::ptrdiff_t i1) {
    for (ad::Index i = i0; i < i1; ++i) {
      T* out = n.value.data() + i * cols;
      int* am = argmax.data() + i * cols;
      const int e0 = g.offset[i], e1 = g.offset[i + 1];
      if (e0 == e1) {
        std::fill(out, out + cols, T(0));
        continue;
      }
      const T* first = X.data() + static_cast<ad::Index>(g.source[e0]) * cols;
      for (ad::Index c = 0; c < cols; ++c) out[c] = first[c], am[c] = g.source[e0];
      for (int e = e0 + 1; e < e1; ++e) {
        const int j = g.source[e];
        const T* row = X.data() + static_cast<ad::Index>(j) * cols;
        for (ad::Index c = 0; c < cols; ++c)
          if (row[c] > out[c]) out[c] = row[c], am[c] = j;
      }
    }
  });
  t.store_ints(n, 0, argmax);
  return t.record(n, [](ad::Tape<T>& t, const ad::Node<T>& n) {
    const auto am = t.ints(n, 0);
    ad::Matrix<T>& gx = t.grad(n.in[0]);
    const ad::Index cols = n.value.cols();
    // Serial: several nodes may share an argmax row.
    for (ad::Index i = 0; i < n.value.rows(); ++i)
      for (ad::Index c = 0; c < cols; ++c)
        if (const int j = am[static_cast<std::size_t>(i * cols + c)]; j >= 0) gx(j, c) += n.grad(i, c);
  });
}

// out[i] = sum_e w_e x[source_e];  dx[source_e] += w_e dout[target_e]
// Int slot 0: source, slot 1: target; saved: the weights (#E x 1).
template <class T>
ad::Tensor<T> neighbor_weighted_sum(const ad::Tensor<T>& x, const Graph& g, std::span<const T> weight) {
  check_rows("neighbor_weighted_sum", x, g);
  if (weight.size() != g.source.size())
    ad::throw_shape_error("neighbor_weighted_sum",
                          std::to_string(weight.size()) + " weights for " + std::to_string(g.num_edges()) + " edges");
  ad::Tape<T>& t = x.tape();
  const ad::Matrix<T>& X = t.value(x);
  const ad::Index cols = X.cols();
  ad::Node<T>& n = t.push("neighbor_weighted_sum", {x}, g.num_nodes, cols);
  n.value.setZero();
  pm::parallel_for(g.num_nodes, row_grain(cols), [&](std::ptrdiff_t i0, std::ptrdiff_t i1) {
    for (ad::Index i = i0; i < i1; ++i)
      for (int e = g.offset[i]; e < g.offset[i + 1]; ++e) n.value.row(i) += weight[e] * X.row(g.source[e]);
  });
  n.saved = Eigen::Map<const ad::Matrix<T>>(weight.data(), static_cast<ad::Index>(weight.size()), 1);
  t.store_ints(n, 0, g.source);
  t.store_ints(n, 1, g.target);
  return t.record(n, [](ad::Tape<T>& t, const ad::Node<T>& n) {
    const auto source = t.ints(n, 0), target = t.ints(n, 1);
    ad::Matrix<T>& gx = t.grad(n.in[0]);
    // Serial in edge order: several edges share a source row.
    for (std::size_t e = 0; e < source.size(); ++e)
      gx.row(source[e]) += n.saved(static_cast<ad::Index>(e), 0) * n.grad.row(target[e]);
  });
}

#define PM_INSTANTIATE(T)                                                     \
  template ad::Tensor<T> neighbor_max(const ad::Tensor<T>&, const Graph&);    \
  template ad::Tensor<T> neighbor_weighted_sum(const ad::Tensor<T>&, const Graph&, std::span<const T>);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::nn
