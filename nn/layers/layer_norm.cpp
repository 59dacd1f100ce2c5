#include "nn/layers/layer_norm.h"

#include "common/error.h"
#include "nn/layers/bind.h"

namespace pm::nn {

template <class T>
LayerNorm<T>::LayerNorm(const std::string& name, int channels, T eps)
    : gain_(name + ".gain", ad::Matrix<T>::Ones(1, channels)),
      shift_(name + ".shift", ad::Matrix<T>::Zero(1, channels)),
      eps_(eps) {
  if (channels < 1) throw InputError("LayerNorm " + name + ": channels must be >= 1");
}

template <class T>
ad::Tensor<T> LayerNorm<T>::forward(const ad::Tensor<T>& x) {
  ad::Tape<T>& t = x.tape();
  return ad::layer_norm(x, eps_) * bind(t, gain_) + bind(t, shift_);
}

template class LayerNorm<float>;
template class LayerNorm<double>;

}  // namespace pm::nn
