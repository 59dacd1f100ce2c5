#include "recon/phantom/swept_tube.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

#include "common/error.h"

namespace pm::phantom {

SweptTube::SweptTube(geo::MatX3d centre, Eigen::VectorXd half_n, Eigen::VectorXd half_b, double cap_start,
                     double cap_end)
    : C_(std::move(centre)), a_(std::move(half_n)), b_(std::move(half_b)), cap0_(cap_start), cap1_(cap_end) {
  const Eigen::Index K = C_.rows();
  if (K < 2 || a_.size() != K || b_.size() != K) throw InputError("SweptTube: need >= 2 points and one radius each");
  if ((a_.array() <= 0).any() || (b_.array() <= 0).any() || !(cap0_ > 0) || !(cap1_ > 0))
    throw InputError("SweptTube: semi-axes and caps must be > 0");
  T_.resize(K, 3);
  N_.resize(K, 3);
  B_.resize(K, 3);
  for (Eigen::Index i = 0; i < K; ++i) {
    const Eigen::Index i0 = std::max<Eigen::Index>(i - 1, 0), i1 = std::min<Eigen::Index>(i + 1, K - 1);
    const Eigen::Vector3d t = (C_.row(i1) - C_.row(i0)).transpose().normalized();
    Eigen::Vector3d b = Eigen::Vector3d::UnitX() - t.x() * t;
    if (b.norm() < 1e-6) b = Eigen::Vector3d::UnitY() - t.y() * t;
    b.normalize();
    T_.row(i) = t.transpose();
    B_.row(i) = b.transpose();
    N_.row(i) = t.cross(b).transpose();
  }
  // Coarse points about every 8 mm; the fine search covers +-2 strides around the best.
  const double mean_step = length() / std::max<Eigen::Index>(K - 1, 1);
  stride_ = std::max(1, static_cast<int>(8.0 / std::max(mean_step, 1e-3)));
}

void SweptTube::add_bulge(const Eigen::Vector3d& centre, double radius, double blend) {
  if (!(radius > 0) || !(blend > 0)) throw InputError("SweptTube: bulge radius and blend must be > 0");
  bulges_.push_back({centre, radius, blend});
}

double SweptTube::tube_value(const Eigen::Vector3d& p) const {
  const int K = static_cast<int>(C_.rows());
  int best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < K; i += stride_) {
    const double d2 = (C_.row(i).transpose() - p).squaredNorm();
    if (d2 < best_d2) best_d2 = d2, best = i;
  }
  const int lo = std::max(0, best - 2 * stride_), hi = std::min(K - 1, best + 2 * stride_);
  int seg = lo;
  double seg_t = 0.0;
  best_d2 = std::numeric_limits<double>::infinity();
  for (int i = lo; i < std::max(hi, lo + 1); ++i) {
    const Eigen::Vector3d c0 = C_.row(i).transpose();
    const Eigen::Vector3d e = C_.row(i + 1).transpose() - c0;
    const double t = std::clamp((p - c0).dot(e) / e.squaredNorm(), 0.0, 1.0);
    const double d2 = (p - c0 - t * e).squaredNorm();
    if (d2 < best_d2) best_d2 = d2, seg = i, seg_t = t;
  }
  const auto lerp = [&](const auto& M) -> Eigen::Vector3d {
    return ((1.0 - seg_t) * M.row(seg) + seg_t * M.row(seg + 1)).transpose();
  };
  const Eigen::Vector3d d = p - lerp(C_);
  const double a = (1.0 - seg_t) * a_[seg] + seg_t * a_[seg + 1];
  const double b = (1.0 - seg_t) * b_[seg] + seg_t * b_[seg + 1];
  double c = std::min(a, b);
  const Eigen::Vector3d t = lerp(T_);
  const double w = d.dot(t);
  if (seg == 0 && seg_t == 0.0 && w < 0.0) c = cap0_;
  if (seg == K - 2 && seg_t == 1.0 && w > 0.0) c = cap1_;
  const double u = d.dot(lerp(N_)), v = d.dot(lerp(B_));
  const double r = std::sqrt(u * u / (a * a) + v * v / (b * b) + w * w / (c * c));
  return (r - 1.0) * std::min(a, b);
}

double SweptTube::value(const Eigen::Vector3d& p) const {
  double f = tube_value(p);
  for (const auto& bulge : bulges_) {
    const double g = (p - bulge.centre).norm() - bulge.radius;
    // Polynomial smooth minimum (Quilez): equals min(f, g) when |f - g| >= blend.
    const double k = bulge.blend;
    const double h = std::clamp(0.5 + 0.5 * (g - f) / k, 0.0, 1.0);
    f = g * (1.0 - h) + f * h - k * h * (1.0 - h);
  }
  return f;
}

Box SweptTube::bounds() const {
  const double r = std::max({a_.maxCoeff(), b_.maxCoeff(), cap0_, cap1_});
  Box box{C_.colwise().minCoeff().transpose().array() - r, C_.colwise().maxCoeff().transpose().array() + r};
  for (const auto& bulge : bulges_) {
    box.min = box.min.cwiseMin(bulge.centre - Eigen::Vector3d::Constant(bulge.radius + bulge.blend));
    box.max = box.max.cwiseMax(bulge.centre + Eigen::Vector3d::Constant(bulge.radius + bulge.blend));
  }
  return box;
}

void SweptTube::translate(const Eigen::Vector3d& t) {
  C_.rowwise() += t.transpose();
  for (auto& bulge : bulges_) bulge.centre += t;
}

double SweptTube::volume_estimate() const {
  const double pi = std::numbers::pi;
  double v = 0.0;
  for (Eigen::Index i = 0; i + 1 < C_.rows(); ++i) {
    const double ds = (C_.row(i + 1) - C_.row(i)).norm();
    v += ds * pi * 0.5 * (a_[i] * b_[i] + a_[i + 1] * b_[i + 1]);
  }
  const Eigen::Index K = C_.rows();
  v += 2.0 / 3.0 * pi * (a_[0] * b_[0] * cap0_ + a_[K - 1] * b_[K - 1] * cap1_);  // half-ellipsoids
  return v;
}

double SweptTube::length() const {
  double s = 0.0;
  for (Eigen::Index i = 0; i + 1 < C_.rows(); ++i) s += (C_.row(i + 1) - C_.row(i)).norm();
  return s + cap0_ + cap1_;
}

}  // namespace pm::phantom
