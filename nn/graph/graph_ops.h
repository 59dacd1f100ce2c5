// Fused graph ops for the layers (same pattern as autodiff/ops_*.cpp): aggregations over the
// neighbours of a Graph without materialising the #E x C edge tensor.
//
//   neighbor_max(x, g)            out[i] = max over edges j -> i of x[j]  (column-wise)
//   neighbor_weighted_sum(x, g, w) out[i] = sum over edges e = (j -> i) of w[e] x[j]
//
// x has g.num_sources rows; out has g.num_nodes rows. A node without neighbours gets 0.
// The weights are constants (structure, e.g. RBF gates of a fixed template), #E entries.
// Throws ad::ShapeError when x's rows or the weight count do not match the graph.
#pragma once

#include <span>

#include "autodiff/tape.h"
#include "nn/graph/graph.h"

namespace pm::nn {

template <class T> ad::Tensor<T> neighbor_max(const ad::Tensor<T>& x, const Graph& g);
template <class T> ad::Tensor<T> neighbor_weighted_sum(const ad::Tensor<T>& x, const Graph& g, std::span<const T> weight);

}  // namespace pm::nn
