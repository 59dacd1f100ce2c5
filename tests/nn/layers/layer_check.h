// Gradient check of a whole layer with the shared harness: the layer's parameters are routed to
// extra harness inputs through nn::ParameterOverride, so CHECK_GRADIENT differentiates with
// respect to the inputs and every weight at once.
#pragma once

#include "nn/layers/bind.h"
#include "tests/support/gradcheck.h"

namespace pm::test {

using LayerFn = std::function<TensorD(ad::Tape<double>&, const std::vector<TensorD>&)>;

// inputs: the layer's data inputs; fn receives them (first inputs.size() tensors) and runs the layer.
inline GradCheckResult layer_gradcheck(const LayerFn& fn, const std::vector<ad::Parameter<double>*>& params,
                                       std::vector<Md> inputs, const GradCheckOptions& options = {}) {
  const std::size_t n = inputs.size();
  for (auto* p : params) inputs.push_back(p->value);
  Builder builder = [&](ad::Tape<double>& t, const std::vector<TensorD>& in) {
    nn::ParameterOverride<double>::Entries entries;
    for (std::size_t k = 0; k < params.size(); ++k) entries.emplace_back(params[k], in[n + k]);
    nn::ParameterOverride<double> guard(std::move(entries));
    return fn(t, std::vector<TensorD>(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n)));
  };
  return gradcheck(builder, inputs, options);
}

}  // namespace pm::test
