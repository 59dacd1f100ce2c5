#include "geometry/slice_interpolation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/distance_transform.h"

namespace pm::geo {
namespace {

int thick_axis(const Mask& mask, int requested) {
  if (requested >= 0) return requested;
  const Eigen::Vector3d h = mask.spacing();
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (h[a] > h[axis]) axis = a;
  return axis;
}

// New slices per old spacing, as a double: it is checked against the limit before becoming an int.
double upsampling_factor(const Mask& mask, int axis, const SliceInterpolationOptions& options) {
  if (options.factor > 0) return options.factor;
  const Eigen::Vector3d h = mask.spacing();
  double target = options.target_spacing_mm;
  if (target == 0.0) target = std::min(h[(axis + 1) % 3], h[(axis + 2) % 3]);
  return std::max(1.0, std::round(h[axis] / target));
}

}  // namespace

ScalarField interpolate_slices(const Mask& mask, const SliceInterpolationOptions& options) {
  const auto& n = mask.dims;
  if (n[0] <= 0 || n[1] <= 0 || n[2] <= 0 ||
      mask.data.size() != static_cast<std::size_t>(n[0]) * n[1] * n[2])
    throw InputError("interpolate_slices mask: empty or data size does not match dims");
  if (options.axis < -1 || options.axis > 2)
    throw InputError("interpolate_slices axis: expected -1, 0, 1 or 2, got " + std::to_string(options.axis));
  if (options.factor < 0) throw InputError("interpolate_slices factor: must be >= 0");
  if (!(options.target_spacing_mm >= 0.0))
    throw InputError("interpolate_slices target_spacing_mm: must be >= 0");

  const int axis = thick_axis(mask, options.axis);
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  const int ns = n[axis];
  const std::size_t slice_size = static_cast<std::size_t>(n[a1]) * n[a2];
  const double factor = upsampling_factor(mask, axis, options);
  char what[160];
  std::snprintf(what, sizeof what, "the slice interpolation (%.4g new slices per %.4g mm slice, %d x %d pixels) would build",
                factor, mask.spacing()[axis], n[a1], n[a2]);
  check_limit(((ns + 1) * factor + 1) * static_cast<double>(slice_size), options.max_voxels, limit_voxels, what,
              "voxels");
  const int f = static_cast<int>(factor);
  const std::ptrdiff_t stride[3] = {1, n[0], static_cast<std::ptrdiff_t>(n[0]) * n[1]};
  const Eigen::Vector3d h = mask.spacing();
  const float diagonal = static_cast<float>(std::hypot(h[a1] * n[a1], h[a2] * n[a2]));

  // Old slices -1 .. ns as rows 0 .. ns + 1, each a (a1 fastest, a2) image.
  const ScalarField sdf = signed_distance(mask, {axis});
  std::vector<float> slices((ns + 2) * slice_size);
  std::vector<int> has_inside(ns + 2, 0);
  for (int k = 0; k < ns; ++k) {
    float* out = slices.data() + (k + 1) * slice_size;
    for (int y = 0; y < n[a2]; ++y)
      for (int x = 0; x < n[a1]; ++x) {
        const std::size_t at = k * stride[axis] + x * stride[a1] + y * stride[a2];
        out[x + static_cast<std::size_t>(n[a1]) * y] = std::max(sdf.data[at], -diagonal);
        has_inside[k + 1] |= mask.data[at] != 0;
      }
  }
  std::vector<int> organ;
  for (int r = 0; r < ns + 2; ++r)
    if (has_inside[r]) organ.push_back(r);
  if (organ.empty()) {
    std::fill(slices.begin(), slices.end(), static_cast<float>(h[axis]));
  } else {
    for (int r = 0; r < ns + 2; ++r) {
      if (has_inside[r]) continue;
      int nearest = organ[0];
      for (int o : organ)
        if (std::abs(o - r) < std::abs(nearest - r)) nearest = o;
      const float* src = slices.data() + nearest * slice_size;
      float* dst = slices.data() + r * slice_size;
      for (std::size_t i = 0; i < slice_size; ++i) dst[i] = std::abs(src[i]);
    }
  }

  std::array<int, 3> dims = n;
  dims[axis] = (ns + 1) * f + 1;
  Eigen::Matrix4d to_old = Eigen::Matrix4d::Identity();
  to_old(axis, axis) = 1.0 / f;
  to_old(axis, 3) = -1.0;
  ScalarField field(dims, mask.voxel_to_world * to_old);
  const std::ptrdiff_t out_stride[3] = {1, dims[0], static_cast<std::ptrdiff_t>(dims[0]) * dims[1]};
  parallel_for(dims[axis], 8, [&](std::ptrdiff_t m0, std::ptrdiff_t m1) {
    for (std::ptrdiff_t m = m0; m < m1; ++m) {
      const int r0 = static_cast<int>(m / f), r1 = std::min(r0 + 1, ns + 1);
      const float w = static_cast<float>(m - static_cast<std::ptrdiff_t>(r0) * f) / static_cast<float>(f);
      const float* s0 = slices.data() + r0 * slice_size;
      const float* s1 = slices.data() + r1 * slice_size;
      for (int y = 0; y < n[a2]; ++y)
        for (int x = 0; x < n[a1]; ++x) {
          const std::size_t i = x + static_cast<std::size_t>(n[a1]) * y;
          field.data[m * out_stride[axis] + x * out_stride[a1] + y * out_stride[a2]] =
              (1.0f - w) * s0[i] + w * s1[i];
        }
    }
  });
  return field;
}

}  // namespace pm::geo
