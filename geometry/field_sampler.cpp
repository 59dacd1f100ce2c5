#include "geometry/field_sampler.h"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "common/error.h"

namespace pm::geo {

FieldSampler::FieldSampler(const ScalarField& field) : field_(&field) {
  if (field.dims[0] < 1 || field.dims[1] < 1 || field.dims[2] < 1 ||
      field.data.size() != static_cast<std::size_t>(field.dims[0]) * field.dims[1] * field.dims[2])
    throw InputError("field sampler: the field is empty or its data does not match its dims");
  const Eigen::Matrix3d A = field.voxel_to_world.topLeftCorner<3, 3>();
  const double det = A.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-300) throw InputError("field sampler: the field's affine is singular");
  world_to_voxel_ = A.inverse();
  offset_ = -world_to_voxel_ * field.voxel_to_world.block<3, 1>(0, 3);
}

// With u clamped into [0, n-1] per axis, i = min(floor(u), n-2) and t = u - i in [0, 1]:
//   f = sum over the 8 corners c of w_c f_c, w_c = prod_a (c_a ? t_a : 1 - t_a);
//   df/dt_a = sum_c (c_a ? 1 : -1) prod_{b != a} (...) f_c, and 0 where axis a was clamped or has
//   a single voxel.
double FieldSampler::value(const Eigen::Vector3d& x, Eigen::Vector3d* gradient) const {
  const ScalarField& f = *field_;
  const Eigen::Vector3d u = world_to_voxel_ * x + offset_;
  int i0[3];
  double t[3];
  bool live[3];  // the value varies with u along this axis here
  for (int a = 0; a < 3; ++a) {
    const int n = f.dims[static_cast<std::size_t>(a)];
    const double c = std::clamp(u[a], 0.0, static_cast<double>(n - 1));
    live[a] = n > 1 && u[a] > 0.0 && u[a] < static_cast<double>(n - 1);
    i0[a] = n > 1 ? std::min(static_cast<int>(std::floor(c)), n - 2) : 0;
    t[a] = n > 1 ? c - i0[a] : 0.0;
  }
  const int step[3] = {f.dims[0] > 1 ? 1 : 0, f.dims[1] > 1 ? 1 : 0, f.dims[2] > 1 ? 1 : 0};
  double corner[2][2][2];
  for (int c = 0; c < 8; ++c) {
    const int a = c & 1, b = (c >> 1) & 1, d = (c >> 2) & 1;
    corner[a][b][d] = static_cast<double>(f.at(i0[0] + a * step[0], i0[1] + b * step[1], i0[2] + d * step[2]));
  }
  // Interpolate along x, then y, then z, keeping the partial derivatives.
  double value = 0;
  Eigen::Vector3d du = Eigen::Vector3d::Zero();
  for (int c = 0; c < 8; ++c) {
    const int a = c & 1, b = (c >> 1) & 1, d = (c >> 2) & 1;
    const double wx = a ? t[0] : 1 - t[0], wy = b ? t[1] : 1 - t[1], wz = d ? t[2] : 1 - t[2];
    const double v = corner[a][b][d];
    value += wx * wy * wz * v;
    du[0] += (a ? 1.0 : -1.0) * wy * wz * v;
    du[1] += (b ? 1.0 : -1.0) * wx * wz * v;
    du[2] += (d ? 1.0 : -1.0) * wx * wy * v;
  }
  if (gradient) {
    for (int a = 0; a < 3; ++a)
      if (!live[a]) du[a] = 0;
    *gradient = world_to_voxel_.transpose() * du;
  }
  return value;
}

}  // namespace pm::geo
