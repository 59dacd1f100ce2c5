// A closed tube swept along a smooth centreline with an elliptical cross-section and
// half-ellipsoid end caps: the rectum (long, curved) and the uterus (short, pear-shaped, flexed).
//
//   centre   K x 3 polyline points (mm), K >= 2, nearly equal spacing (~1 mm), no cusp
//   half_n   K semi-axes along the frame's N direction (in the bending plane: antero-posterior)
//   half_b   K semi-axes along B (the world x axis made orthogonal to the tangent: left-right)
//   caps     lengths of the end caps along the tangent at the first and the last point
// Frames: T = tangent (central differences), B = normalise(x - (x.T) T), N = T x B.
// value(p): the nearest point c(s*) of the polyline (parameter s* interpolated on the nearest
// segment); d = p - c(s*), u = d.N, v = d.B, w = d.T;
//   value = (sqrt((u/a)^2 + (v/b)^2 + (w/c)^2) - 1) * min(a, b)
// with a, b interpolated at s*, c = the cap length when s* is clamped at an end, else min(a, b)
// (w ~ 0 there). Genus 0 as long as the bending radius of the centreline exceeds the half-axes.
// Bulges (e.g. a fibroid) are spheres joined by a smooth minimum of width `blend` mm; their
// centre should lie inside the tube so that the union stays genus 0 (check the mesh).
// Throws InputError on K < 2, mismatched sizes, a non-positive semi-axis or cap.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/mesh.h"
#include "recon/phantom/implicit.h"

namespace pm::phantom {

class SweptTube final : public Implicit {
public:
  SweptTube(geo::MatX3d centre, Eigen::VectorXd half_n, Eigen::VectorXd half_b, double cap_start, double cap_end);

  void add_bulge(const Eigen::Vector3d& centre, double radius, double blend);

  double value(const Eigen::Vector3d& p) const override;
  Box bounds() const override;
  void translate(const Eigen::Vector3d& t) override;

  // Volume estimate (mm^3) without bulges: integral of pi a b ds plus two half-ellipsoid caps.
  double volume_estimate() const;
  // Arc length of the centreline plus the two caps (mm).
  double length() const;
  const geo::MatX3d& centreline() const { return C_; }
  // Frame and semi-axes at polyline point i.
  Eigen::Vector3d normal(int i) const { return N_.row(i).transpose(); }
  Eigen::Vector3d binormal(int i) const { return B_.row(i).transpose(); }
  double half_n(int i) const { return a_[i]; }
  double half_b(int i) const { return b_[i]; }

private:
  struct Bulge {
    Eigen::Vector3d centre;
    double radius, blend;
  };
  double tube_value(const Eigen::Vector3d& p) const;

  geo::MatX3d C_, T_, N_, B_;
  Eigen::VectorXd a_, b_;
  double cap0_, cap1_;
  int stride_;  // coarse search step along the polyline
  std::vector<Bulge> bulges_;
};

}  // namespace pm::phantom
