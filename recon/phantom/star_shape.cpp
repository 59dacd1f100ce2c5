#include "recon/phantom/star_shape.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.h"

namespace pm::phantom {

namespace {

// Visits unit directions on a latitude-longitude grid with their solid-angle weights.
template <class F>
void for_each_direction(int n_theta, F&& visit) {
  const double pi = std::numbers::pi;
  const int n_phi = 2 * n_theta;
  for (int t = 0; t < n_theta; ++t) {
    // Midpoint rule in cos(theta): equal-area bands.
    const double z = 1.0 - (2.0 * t + 1.0) / n_theta;
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    for (int p = 0; p < n_phi; ++p) {
      const double phi = 2.0 * pi * (p + 0.5) / n_phi;
      visit(Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z), 4.0 * pi / (n_theta * n_phi));
    }
  }
}

}  // namespace

StarShape::StarShape(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes, const Eigen::Vector3d& semi_axes,
                     std::vector<RadialBump> bumps)
    : centre_(centre), axes_(axes), semi_axes_(semi_axes), bumps_(std::move(bumps)) {
  if ((semi_axes.array() <= 0.0).any()) throw InputError("StarShape: semi-axes must be > 0");
  for (auto& b : bumps_) {
    if (!(b.amplitude > -1.0) || !(b.width > 0.0)) throw InputError("StarShape: bump amplitude must be > -1, width > 0");
    b.direction.normalize();
  }
  for_each_direction(48, [&](const Eigen::Vector3d& u, double) { max_radius_ = std::max(max_radius_, radius(u)); });
  max_radius_ *= 1.05;  // the sampled maximum may miss a peak by a little
}

double StarShape::radius(const Eigen::Vector3d& u) const {
  const double e = std::pow(u.x() / semi_axes_.x(), 2) + std::pow(u.y() / semi_axes_.y(), 2) +
                   std::pow(u.z() / semi_axes_.z(), 2);
  double r = 1.0 / std::sqrt(e);
  for (const auto& b : bumps_) r *= 1.0 + b.amplitude * std::exp(-(1.0 - u.dot(b.direction)) / (b.width * b.width));
  return r;
}

double StarShape::value(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = axes_.transpose() * (p - centre_);
  const double n = q.norm();
  if (n < 1e-12) return -radius(Eigen::Vector3d(0, 0, 1));
  return n - radius(q / n);
}

Box StarShape::bounds() const {
  return {centre_.array() - max_radius_, centre_.array() + max_radius_};
}

double StarShape::volume() const {
  double v = 0.0;
  for_each_direction(160, [&](const Eigen::Vector3d& u, double w) { v += w * std::pow(radius(u), 3) / 3.0; });
  return v;
}

void StarShape::scale(double f) {
  PELVIMESH_ASSERT(f > 0.0);
  semi_axes_ *= f;
  max_radius_ *= f;
}

}  // namespace pm::phantom
