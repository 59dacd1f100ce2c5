#include "optim/losses/exclusion_loss.h"

#include <algorithm>

#include "optim/losses/mesh_losses.h"

namespace pm::optim {

// r_vb = m - s g_b(x_v), L = 1/#V sum relu(r)^2; x = v / s + c, so dr/dv = -s dg/dx / s = -dg/dx
// and dL/dv = -2/#V sum_b relu(r_vb) (grad phi_b - grad phi_own) / 2.
template <class T>
T exclusion_term(const ad::Matrix<T>& V, const ExclusionFields& fields, const geo::CanonicalFrame& frame,
                 ad::Matrix<T>* gradient) {
  if (V.cols() != 3 || V.rows() == 0) ad::throw_shape_error("exclusion_loss", "expected #V x 3 vertices");
  if (gradient) gradient->setZero(V.rows(), 3);
  if (fields.neighbours.empty()) return T(0);
  const geo::FieldSampler own(fields.own);
  std::vector<geo::FieldSampler> others;
  others.reserve(fields.neighbours.size());
  for (const auto& b : fields.neighbours) others.emplace_back(b);
  const double s = frame.scale, m = s * fields.margin_mm;
  const double inv_n = 1.0 / static_cast<double>(V.rows());
  double total = 0;
  for (ad::Index v = 0; v < V.rows(); ++v) {
    const Eigen::Vector3d c(static_cast<double>(V(v, 0)), static_cast<double>(V(v, 1)), static_cast<double>(V(v, 2)));
    const Eigen::Vector3d x = c / s + frame.center.transpose();
    Eigen::Vector3d grad_own, grad_b;
    const double phi_own = own.value(x, gradient ? &grad_own : nullptr);
    for (const geo::FieldSampler& b : others) {
      const double phi_b = b.value(x, gradient ? &grad_b : nullptr);
      const double r = m - s * 0.5 * (phi_b - phi_own);
      if (r <= 0) continue;
      total += r * r;
      if (gradient) {
        const Eigen::Vector3d g = -2.0 * inv_n * r * 0.5 * (grad_b - grad_own);
        for (int a = 0; a < 3; ++a) (*gradient)(v, a) += static_cast<T>(g[a]);
      }
    }
  }
  return static_cast<T>(total * inv_n);
}

template <class T>
ad::Tensor<T> exclusion_loss(const ad::Tensor<T>& V, const ExclusionFields& fields, const geo::CanonicalFrame& frame) {
  ad::Matrix<T> gradient;
  const bool needs = V.tape().grad_enabled() && V.tape().needs_grad(V.id());
  const T value = exclusion_term(V.value(), fields, frame, needs ? &gradient : nullptr);
  if (!needs) gradient.setZero(V.rows(), 3);
  return record_term("exclusion_loss", V, value, gradient);
}

#define PM_INSTANTIATE(T)                                                                      \
  template T exclusion_term(const ad::Matrix<T>&, const ExclusionFields&, const geo::CanonicalFrame&, ad::Matrix<T>*); \
  template ad::Tensor<T> exclusion_loss(const ad::Tensor<T>&, const ExclusionFields&, const geo::CanonicalFrame&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::optim
