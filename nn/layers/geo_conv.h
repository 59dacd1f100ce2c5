// Geometry-aware convolution (paper eq. 1-2) over a fixed template mesh level.
//
//   gate   w_ij = exp(-|v_i - v_j|^2 / (2 sigma^2))   over the mesh neighbours j of i and j = i
//   y_i    = sum_j w_ij x_j W + b                      (x #N x in, W in x out, y #N x out)
//
// METHOD.md §3: eq. 2 as printed multiplies the gate twice; the default here applies it once
// (GateMode::single). GateMode::squared (w_ij^2, i.e. exp(-d^2 / sigma^2)) is kept for the
// measurement that could overturn this; no such measurement has been made yet.
// The self term (w_ii = 1) is included so a vertex keeps its own feature, as in a 3x3 kernel's
// centre tap. sigma is given in canonical units; the model sets sigma = sigma_factor x the mean
// edge length of the level. The gates are constants (the template is fixed), so the layer is a
// fixed sparse operator followed by a linear map; the product is ordered to run the sparse sum on
// the narrower side. Initialisation: W as a Linear (linear.h), b = 0.
// Parameters "<name>.weight", "<name>.bias".
#pragma once

#include <string>
#include <vector>

#include "nn/graph/graph.h"
#include "nn/layers/linear.h"

namespace pm::nn {

enum class GateMode { single, squared };

// Gates for every edge of `g` (which should include self loops: with_self_loops). V #V x 3 the
// level's vertex positions. Throws InputError when sigma <= 0 or V does not match the graph.
std::vector<double> rbf_gates(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V, const Graph& g,
                              double sigma, GateMode mode = GateMode::single);

// Mean edge length of a graph embedded by V (over its non-loop edges; 0 if none).
double mean_edge_length(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V, const Graph& g);

template <class T>
class GeoConv {
public:
  GeoConv() = default;
  GeoConv(const std::string& name, int in, int out, Rng& rng);

  // gates: one per edge of g, from rbf_gates (converted to T).
  ad::Tensor<T> forward(const ad::Tensor<T>& x, const Graph& g, std::span<const T> gates);
  // The "1DConv" ablation (paper Table 2): the same W and b with no neighbourhood, y_i = x_i W + b.
  ad::Tensor<T> forward_pointwise(const ad::Tensor<T>& x) { return linear_.forward(x); }
  std::vector<ad::Parameter<T>*> parameters() { return linear_.parameters(); }

private:
  Linear<T> linear_;
};

}  // namespace pm::nn
