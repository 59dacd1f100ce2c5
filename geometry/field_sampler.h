// Trilinear sampling of a scalar field (e.g. a signed distance in mm) at world points, with its
// gradient: the structure the non-interpenetration term of one patient's organs reads.
//
//   field  a ScalarField (dims, voxel_to_world, data; voxel centres at integer indices)
// value(x) interpolates the eight voxel centres around the voxel coordinate u = A^-1 x; a point
// outside the grid takes the value at the nearest point of the grid's box (u clamped per axis), so
// the gradient along a clamped axis is 0. The gradient is d value / d x in world units (the
// chain rule through the affine: grad_x = A3^-T grad_u). Inside a cell the field is smooth; on a
// cell face it is continuous with a kink (one-sided gradients), as any trilinear field.
// Throws InputError for an empty field, a size that does not match dims, or a singular affine.
// The sampler keeps a reference to the field: the field must outlive it.
#pragma once

#include <Eigen/Core>

#include "geometry/image.h"

namespace pm::geo {

class FieldSampler {
public:
  explicit FieldSampler(const ScalarField& field);

  // The interpolated value at world point x; its world gradient into *gradient unless null.
  double value(const Eigen::Vector3d& x, Eigen::Vector3d* gradient = nullptr) const;

  const ScalarField& field() const { return *field_; }

private:
  const ScalarField* field_;
  Eigen::Matrix3d world_to_voxel_;  // A3^-1
  Eigen::Vector3d offset_;          // -A3^-1 t
};

}  // namespace pm::geo
