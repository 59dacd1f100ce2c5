#include "nn/layers/linear.h"

#include <cmath>

#include "common/error.h"
#include "nn/layers/bind.h"

namespace pm::nn {

template <class T>
Linear<T>::Linear(const std::string& name, int in, int out, Rng& rng, Options options) : has_bias_(options.bias) {
  if (in < 1 || out < 1) throw InputError("Linear " + name + ": sizes must be >= 1");
  ad::Matrix<T> w(in, out);
  const double bound = options.init_scale / std::sqrt(static_cast<double>(in));
  for (ad::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<T>(rng.uniform(-bound, bound));
  weight_ = ad::Parameter<T>(name + ".weight", w);
  bias_ = ad::Parameter<T>(name + ".bias", ad::Matrix<T>::Zero(1, out));
}

template <class T>
ad::Tensor<T> Linear<T>::forward(const ad::Tensor<T>& x) {
  ad::Tape<T>& t = x.tape();
  ad::Tensor<T> y = ad::matmul(x, bind(t, weight_));
  return has_bias_ ? y + bind(t, bias_) : y;
}

template <class T>
std::vector<ad::Parameter<T>*> Linear<T>::parameters() {
  if (has_bias_) return {&weight_, &bias_};
  return {&weight_};
}

template class Linear<float>;
template class Linear<double>;

}  // namespace pm::nn
