#include "optim/losses/displacement_loss.h"

namespace pm::optim {

template <class T>
ad::Tensor<T> displacement_loss(const ad::Tensor<T>& d_hat, const ad::Tensor<T>& d) {
  if (d_hat.rows() != d.rows() || d_hat.cols() != d.cols())
    ad::throw_shape_error("displacement_loss", "prediction " + d_hat.shape() + " and target " + d.shape() + " differ");
  if (d_hat.rows() == 0 || d_hat.cols() == 0) ad::throw_shape_error("displacement_loss", "empty displacements");
  // Composite of primitives: each op carries its own gradient (d|x| = sign(x) dx, d x^2 = 2x dx,
  // d mean = 1/n), so there is nothing to derive here.
  const ad::Tensor<T> r = ad::sub(d_hat, d);
  return ad::add(ad::mean(ad::abs(r)), ad::mean(ad::square(r)));
}

template ad::Tensor<float> displacement_loss(const ad::Tensor<float>&, const ad::Tensor<float>&);
template ad::Tensor<double> displacement_loss(const ad::Tensor<double>&, const ad::Tensor<double>&);

}  // namespace pm::optim
