// A star-shaped solid: every ray from its centre leaves it exactly once, so its surface is a
// sphere topologically (genus 0 by construction). Used for the bladder.
//
//   radius(u) = ellipsoid radius along u * prod_b (1 + amplitude_b exp(-(1 - u.dir_b) / width_b^2))
//   value(p)  = |q| - radius(q / |q|),  q = axes^T (p - centre)   (local coordinates)
// u is a unit direction in local coordinates; a bump with amplitude in (-1, 0) is a dent, > 0 a
// bulge; width ~ the bump's angular radius in radians / sqrt(2). radius() must stay > 0: the
// constructor throws InputError if a semi-axis is <= 0 or an amplitude <= -1.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "recon/phantom/implicit.h"

namespace pm::phantom {

struct RadialBump {
  Eigen::Vector3d direction{0, 0, 1};  // local, normalised by the constructor
  double amplitude = 0.0;
  double width = 0.5;
};

class StarShape final : public Implicit {
public:
  // axes: columns are the local x, y, z axes in world coordinates (a rotation).
  StarShape(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes, const Eigen::Vector3d& semi_axes,
            std::vector<RadialBump> bumps);

  double radius(const Eigen::Vector3d& u) const;
  double value(const Eigen::Vector3d& p) const override;
  Box bounds() const override;
  void translate(const Eigen::Vector3d& t) override { centre_ += t; }

  // Enclosed volume (mm^3), (1/3) integral of radius^3 over the sphere (quadrature, rel. error ~1e-5).
  double volume() const;
  // Scales all radii by f > 0.
  void scale(double f);
  const Eigen::Vector3d& centre() const { return centre_; }

private:
  Eigen::Vector3d centre_;
  Eigen::Matrix3d axes_;
  Eigen::Vector3d semi_axes_;
  std::vector<RadialBump> bumps_;
  double max_radius_ = 0.0;
};

}  // namespace pm::phantom
