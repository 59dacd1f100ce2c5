#include "autodiff/ops_nn.h"

#include <cmath>

#include "autodiff/kernels.h"

namespace pm::ad {

// y = (x - mu) * r with r = 1 / sqrt(var + eps), per row of C values:
// dx = r * (dy - mean(dy) - y * mean(dy * y))
template <class T> Tensor<T> layer_norm(const Tensor<T>& a, T eps) {
  Tape<T>& t = a.tape();
  const Matrix<T>& x = t.value(a);
  if (x.cols() == 0) throw_shape_error("layer_norm", "cannot normalise rows of 0 columns");
  Node<T>& n = t.push("layer_norm", {a}, x.rows(), x.cols());
  n.saved.resize(x.rows(), 1);  // r per row
  detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index i = r0; i < r1; ++i) {
      const T mu = x.row(i).mean();
      const T var = (x.row(i).array() - mu).square().mean();
      const T r = T(1) / std::sqrt(var + eps);
      n.saved(i, 0) = r;
      n.value.row(i) = (x.row(i).array() - mu) * r;
    }
  });
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    Matrix<T>& g = t.grad(n.in[0]);
    detail::for_row_blocks(n.value.rows(), n.value.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index i = r0; i < r1; ++i) {
        const auto dy = n.grad.row(i).array();
        const auto y = n.value.row(i).array();
        const T mean_dy = dy.mean();
        const T mean_dy_y = (dy * y).mean();
        g.row(i).array() += n.saved(i, 0) * (dy - mean_dy - y * mean_dy_y);
      }
    });
  });
}

// y = x * m with m in {0, 1/(1-p)} saved;  dx = m dy
template <class T> Tensor<T> dropout(const Tensor<T>& a, double p, Mode mode, Rng& rng) {
  if (!(p >= 0.0 && p < 1.0)) throw_shape_error("dropout", "probability must be in [0, 1)");
  if (mode == Mode::eval || p == 0.0) return a;
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("dropout", {a}, a.rows(), a.cols());
  n.saved.resize(a.rows(), a.cols());
  const T keep_scale = static_cast<T>(1.0 / (1.0 - p));
  for (Index i = 0; i < n.saved.size(); ++i) n.saved.data()[i] = rng.uniform() >= p ? keep_scale : T(0);
  n.value = t.value(a).cwiseProduct(n.saved);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) { t.grad(n.in[0]) += n.grad.cwiseProduct(n.saved); });
}

#define PM_INSTANTIATE(T)                                         \
  template Tensor<T> layer_norm(const Tensor<T>&, T);             \
  template Tensor<T> dropout(const Tensor<T>&, double, Mode, Rng&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::ad
