#include "nn/layers/mlp.h"

#include "common/error.h"

namespace pm::nn {

template <class T>
Mlp<T>::Mlp(const std::string& name, const std::vector<int>& widths, Rng& rng, Options options) : options_(options) {
  if (widths.size() < 2) throw InputError("Mlp " + name + ": needs at least input and output widths");
  if (!(options.dropout >= 0 && options.dropout < 1)) throw InputError("Mlp " + name + ": dropout must be in [0, 1)");
  for (std::size_t k = 0; k + 1 < widths.size(); ++k) {
    const bool last = k + 2 == widths.size();
    typename Linear<T>::Options lo;
    lo.init_scale = last ? options.last_init_scale : 1.0;
    const std::string layer = name + "." + std::to_string(k);
    layers_.emplace_back(layer, widths[k], widths[k + 1], rng, lo);
    if (!last && options.normalization == Normalization::layer_norm) norms_.emplace_back(layer + ".norm", widths[k + 1]);
  }
}

template <class T>
ad::Tensor<T> Mlp<T>::forward(const ad::Tensor<T>& x, ad::Mode mode, Rng* rng) {
  ad::Tensor<T> h = x;
  for (std::size_t k = 0; k < layers_.size(); ++k) {
    h = layers_[k].forward(h);
    if (k + 1 == layers_.size()) break;
    if (!norms_.empty()) h = norms_[k].forward(h);
    h = activate(h, options_.activation);
    if (options_.dropout > 0 && mode == ad::Mode::train) {
      if (!rng) throw InputError("Mlp: dropout in train mode needs an Rng");
      h = ad::dropout(h, options_.dropout, mode, *rng);
    }
  }
  return h;
}

template <class T>
std::vector<ad::Parameter<T>*> Mlp<T>::parameters() {
  std::vector<ad::Parameter<T>*> out;
  for (std::size_t k = 0; k < layers_.size(); ++k) {
    for (auto* p : layers_[k].parameters()) out.push_back(p);
    if (k < norms_.size())
      for (auto* p : norms_[k].parameters()) out.push_back(p);
  }
  return out;
}

template class Mlp<float>;
template class Mlp<double>;

}  // namespace pm::nn
