// EdgeConv (DGCNN, Wang et al. 2019): y_i = max over edges j -> i of h(x_i, x_j - x_i), with
// h(u, v) = act([u, v] W + b) a single linear layer, then an optional LayerNorm of y_i.
//
// The linear identity [x_i, x_j - x_i] W = x_i (W_a - W_b) + x_j W_b  (W = [W_a; W_b], 2 in x out)
// moves the matmul from the #E edges to the #N nodes: one N x in by in x 2 out product gives
// a_i = x_i (W_a - W_b) + b and c_j = x_j W_b. For a nondecreasing activation the maximum also
// commutes with it and with the constant a_i, so
//     y_i = act(a_i + max_j c_j)
// and the edge work is one fused neighbour maximum (nn/graph_ops.h), no #E x out tensor at all.
// For other activations (gelu) the edge tensor a[target] + c[source] is built with two gathers
// and an add, then reduced with segment_max. A node without neighbours gets act(a_i).
//
// x #N x in over the graph's nodes (num_nodes == num_sources). Initialisation: W as a Linear
// with fan-in 2 in (linear.h), b = 0. Parameters "<name>.weight" (2 in x out), "<name>.bias",
// and "<name>.norm.*" when normalised.
#pragma once

#include <string>
#include <vector>

#include "nn/layers/activation.h"
#include "nn/graph/graph.h"
#include "nn/layers/layer_norm.h"
#include "nn/layers/mlp.h"

namespace pm::nn {

struct EdgeConvOptions {
  Activation activation = Activation::leaky_relu;
  Normalization normalization = Normalization::layer_norm;
  double init_scale = 1.0;  // W ~ U(-s / sqrt(2 in), s / sqrt(2 in))
};

template <class T>
class EdgeConv {
public:
  using Options = EdgeConvOptions;

  EdgeConv() = default;
  EdgeConv(const std::string& name, int in, int out, Rng& rng, Options options);
  EdgeConv(const std::string& name, int in, int out, Rng& rng) : EdgeConv(name, in, out, rng, Options{}) {}

  ad::Tensor<T> forward(const ad::Tensor<T>& x, const Graph& g);
  std::vector<ad::Parameter<T>*> parameters();
  int in() const { return in_; }
  int out() const { return out_; }

private:
  Options options_;
  int in_ = 0, out_ = 0;
  ad::Parameter<T> weight_, bias_;
  LayerNorm<T> norm_;
};

// The textbook formulation, for tests and the benchmark: builds the #E x 2 in edge features
// [x_i, x_j - x_i], one #E x 2 in by 2 in x out matmul, activation, segment maximum.
template <class T>
ad::Tensor<T> edge_conv_reference(const ad::Tensor<T>& x, const Graph& g, const ad::Tensor<T>& weight,
                                  const ad::Tensor<T>& bias, Activation activation);

}  // namespace pm::nn
