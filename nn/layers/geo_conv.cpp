#include "nn/layers/geo_conv.h"

#include <cmath>

#include "common/error.h"
#include "nn/layers/bind.h"
#include "nn/graph/graph_ops.h"

namespace pm::nn {

std::vector<double> rbf_gates(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V, const Graph& g,
                              double sigma, GateMode mode) {
  if (!(sigma > 0)) throw InputError("rbf_gates: sigma must be > 0, got " + std::to_string(sigma));
  if (V.rows() != g.num_nodes || g.num_nodes != g.num_sources)
    throw InputError("rbf_gates: " + std::to_string(V.rows()) + " positions for a graph of " +
                     std::to_string(g.num_nodes) + " nodes");
  std::vector<double> w(g.source.size());
  const double power = mode == GateMode::squared ? 2.0 : 1.0;
  for (std::size_t e = 0; e < w.size(); ++e) {
    const double d2 = (V.row(g.target[e]) - V.row(g.source[e])).squaredNorm();
    w[e] = std::exp(-power * d2 / (2 * sigma * sigma));
  }
  return w;
}

double mean_edge_length(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V, const Graph& g) {
  double total = 0;
  int count = 0;
  for (std::size_t e = 0; e < g.source.size(); ++e)
    if (g.source[e] != g.target[e]) total += (V.row(g.target[e]) - V.row(g.source[e])).norm(), ++count;
  return count ? total / count : 0.0;
}

template <class T>
GeoConv<T>::GeoConv(const std::string& name, int in, int out, Rng& rng) : linear_(name, in, out, rng) {}

template <class T>
ad::Tensor<T> GeoConv<T>::forward(const ad::Tensor<T>& x, const Graph& g, std::span<const T> gates) {
  ad::Tape<T>& t = x.tape();
  const ad::Tensor<T> w = bind(t, linear_.weight());
  const ad::Tensor<T> b = bind(t, linear_.bias());
  // sum_j w_ij (x_j W) = (sum_j w_ij x_j) W: aggregate on whichever side is narrower.
  if (linear_.out() < linear_.in()) return neighbor_weighted_sum(ad::matmul(x, w), g, gates) + b;
  return ad::matmul(neighbor_weighted_sum(x, g, gates), w) + b;
}

template class GeoConv<float>;
template class GeoConv<double>;

}  // namespace pm::nn
