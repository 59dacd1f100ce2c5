#include "nn/layers/row_softmax.h"

#include <cmath>

#include "common/parallel.h"

namespace pm::nn {

// y_r = exp(a_r - max a_r) / sum exp(a_r - max a_r);  da_r = y_r * (dy_r - <dy_r, y_r>)
template <class T> ad::Tensor<T> row_softmax(const ad::Tensor<T>& a) {
  ad::Tape<T>& t = a.tape();
  const ad::Matrix<T>& x = t.value(a);
  ad::Node<T>& n = t.push("row_softmax", {a}, x.rows(), x.cols());
  const std::ptrdiff_t grain = std::max<std::ptrdiff_t>(1, (1 << 14) / std::max<ad::Index>(x.cols(), 1));
  if (x.cols() > 0)
    pm::parallel_for(x.rows(), grain, [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (ad::Index r = r0; r < r1; ++r) {
        auto y = n.value.row(r).array();
        y = (x.row(r).array() - x.row(r).maxCoeff()).exp();
        y /= y.sum();
      }
    });
  return t.record(n, [](ad::Tape<T>& t, const ad::Node<T>& n) {
    ad::Matrix<T>& g = t.grad(n.in[0]);
    const std::ptrdiff_t grain = std::max<std::ptrdiff_t>(1, (1 << 14) / std::max<ad::Index>(n.value.cols(), 1));
    pm::parallel_for(n.value.rows(), grain, [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (ad::Index r = r0; r < r1; ++r) {
        const T dot = n.grad.row(r).dot(n.value.row(r));
        g.row(r).array() += n.value.row(r).array() * (n.grad.row(r).array() - dot);
      }
    });
  });
}

template ad::Tensor<float> row_softmax(const ad::Tensor<float>&);
template ad::Tensor<double> row_softmax(const ad::Tensor<double>&);

}  // namespace pm::nn
