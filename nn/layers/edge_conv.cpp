#include "nn/layers/edge_conv.h"

#include <cmath>

#include "common/error.h"
#include "nn/layers/bind.h"
#include "nn/graph/graph_ops.h"

namespace pm::nn {

template <class T>
EdgeConv<T>::EdgeConv(const std::string& name, int in, int out, Rng& rng, Options options)
    : options_(options), in_(in), out_(out) {
  if (in < 1 || out < 1) throw InputError("EdgeConv " + name + ": sizes must be >= 1");
  ad::Matrix<T> w(2 * in, out);
  const double bound = options.init_scale / std::sqrt(2.0 * in);
  for (ad::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<T>(rng.uniform(-bound, bound));
  weight_ = ad::Parameter<T>(name + ".weight", w);
  bias_ = ad::Parameter<T>(name + ".bias", ad::Matrix<T>::Zero(1, out));
  if (options.normalization == Normalization::layer_norm) norm_ = LayerNorm<T>(name + ".norm", out);
}

template <class T>
ad::Tensor<T> EdgeConv<T>::forward(const ad::Tensor<T>& x, const Graph& g) {
  if (g.num_nodes != g.num_sources) throw InputError("EdgeConv: the graph must be on one node set");
  if (x.cols() != in_) ad::throw_shape_error("EdgeConv", "input " + x.shape() + ", expected " + std::to_string(in_) + " columns");
  ad::Tape<T>& t = x.tape();
  const ad::Tensor<T> w = bind(t, weight_);
  const ad::Tensor<T> w_b = ad::slice_rows(w, in_, in_);
  const ad::Tensor<T> w_self = ad::slice_rows(w, 0, in_) - w_b;
  const ad::Tensor<T> both = ad::matmul(x, ad::concat_cols<T>({w_self, w_b}));  // N x 2 out
  const ad::Tensor<T> a = ad::slice_cols(both, 0, out_) + bind(t, bias_);
  const ad::Tensor<T> c = ad::slice_cols(both, out_, out_);
  ad::Tensor<T> y;
  if (is_monotone(options_.activation)) {
    y = activate(a + neighbor_max(c, g), options_.activation);
  } else {
    const ad::Tensor<T> edge = ad::gather_rows(a, g.target) + ad::gather_rows(c, g.source);
    y = ad::segment_max(activate(edge, options_.activation), g.target, g.num_nodes);
    // A node without neighbours: segment_max gives 0; use act(a_i) as in the fused path.
    std::vector<int> isolated;
    for (int i = 0; i < g.num_nodes; ++i)
      if (g.degree(i) == 0) isolated.push_back(i);
    if (!isolated.empty()) {
      ad::Matrix<T> mask = ad::Matrix<T>::Zero(g.num_nodes, 1);
      for (int i : isolated) mask(i, 0) = 1;
      const ad::Tensor<T> m = t.constant(mask);
      y = y * (T(1) - m) + activate(a, options_.activation) * m;
    }
  }
  return options_.normalization == Normalization::layer_norm ? norm_.forward(y) : y;
}

template <class T>
std::vector<ad::Parameter<T>*> EdgeConv<T>::parameters() {
  std::vector<ad::Parameter<T>*> out{&weight_, &bias_};
  if (options_.normalization == Normalization::layer_norm)
    for (auto* p : norm_.parameters()) out.push_back(p);
  return out;
}

template <class T>
ad::Tensor<T> edge_conv_reference(const ad::Tensor<T>& x, const Graph& g, const ad::Tensor<T>& weight,
                                  const ad::Tensor<T>& bias, Activation activation) {
  const ad::Tensor<T> xi = ad::gather_rows(x, g.target);
  const ad::Tensor<T> xj = ad::gather_rows(x, g.source);
  const ad::Tensor<T> features = ad::concat_cols<T>({xi, xj - xi});
  const ad::Tensor<T> h = activate(ad::matmul(features, weight) + bias, activation);
  return ad::segment_max(h, g.target, g.num_nodes);
}

template class EdgeConv<float>;
template class EdgeConv<double>;
template ad::Tensor<float> edge_conv_reference(const ad::Tensor<float>&, const Graph&, const ad::Tensor<float>&,
                                               const ad::Tensor<float>&, Activation);
template ad::Tensor<double> edge_conv_reference(const ad::Tensor<double>&, const Graph&, const ad::Tensor<double>&,
                                                const ad::Tensor<double>&, Activation);

}  // namespace pm::nn
