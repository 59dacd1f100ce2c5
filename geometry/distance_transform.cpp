#include "geometry/distance_transform.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// In place: f[q] <- min_p (h (q - p))^2 + f[p] over one line of n samples (stride apart in d).
// Scratch buffers v (parabola apexes), z (envelope breakpoints), g (copy of f) hold >= n + 1.
void lower_envelope(double* d, std::ptrdiff_t stride, int n, double h, std::vector<int>& v,
                    std::vector<double>& z, std::vector<double>& g) {
  for (int q = 0; q < n; ++q) g[q] = d[q * stride];
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (g[q] == kInf) continue;  // no parabola
    const double xq = h * q;
    double s = -kInf;
    while (k >= 0) {
      const double xv = h * v[k];
      s = ((g[q] + xq * xq) - (g[v[k]] + xv * xv)) / (2.0 * (xq - xv));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -kInf : s;
  }
  if (k < 0) return;  // all infinite: the line stays infinite
  z[k + 1] = kInf;
  int j = 0;
  for (int q = 0; q < n; ++q) {
    const double x = h * q;
    while (z[j + 1] < x) ++j;
    const double dx = x - h * v[j];
    d[q * stride] = dx * dx + g[v[j]];
  }
}

// Squared distance to the voxels where seed(value) holds.
template <class Seed>
std::vector<double> squared_distance(const Mask& mask, int slice_axis, Seed seed) {
  const auto& n = mask.dims;
  std::vector<double> d(mask.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = seed(mask.data[i]) ? 0.0 : kInf;
  const Eigen::Vector3d h = mask.spacing();
  const std::ptrdiff_t stride[3] = {1, n[0], static_cast<std::ptrdiff_t>(n[0]) * n[1]};
  for (int axis = 0; axis < 3; ++axis) {
    if (axis == slice_axis || n[axis] <= 1) continue;
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;  // the two axes that index the lines
    const std::ptrdiff_t lines = static_cast<std::ptrdiff_t>(n[a]) * n[b];
    parallel_for(lines, 256, [&](std::ptrdiff_t l0, std::ptrdiff_t l1) {
      std::vector<int> v(n[axis] + 1);
      std::vector<double> z(n[axis] + 2), g(n[axis] + 1);
      for (std::ptrdiff_t l = l0; l < l1; ++l) {
        const std::ptrdiff_t ia = l % n[a], ib = l / n[a];
        double* line = d.data() + ia * stride[a] + ib * stride[b];
        lower_envelope(line, stride[axis], n[axis], h[axis], v, z, g);
      }
    });
  }
  return d;
}

void validate(const Mask& mask, const DistanceOptions& options) {
  const auto& n = mask.dims;
  if (n[0] < 0 || n[1] < 0 || n[2] < 0 ||
      mask.data.size() != static_cast<std::size_t>(n[0]) * n[1] * n[2])
    throw InputError("distance_transform mask: data size does not match dims");
  if (options.slice_axis < -1 || options.slice_axis > 2)
    throw InputError("distance_transform slice_axis: expected -1, 0, 1 or 2, got " +
                     std::to_string(options.slice_axis));
}

}  // namespace

ScalarField distance_transform(const Mask& mask, const DistanceOptions& options) {
  validate(mask, options);
  const std::vector<double> d2 =
      squared_distance(mask, options.slice_axis, [](std::uint8_t m) { return m != 0; });
  ScalarField out(mask.dims, mask.voxel_to_world);
  for (std::size_t i = 0; i < d2.size(); ++i) out.data[i] = static_cast<float>(std::sqrt(d2[i]));
  return out;
}

ScalarField signed_distance(const Mask& mask, const DistanceOptions& options) {
  validate(mask, options);
  const std::vector<double> to_inside =
      squared_distance(mask, options.slice_axis, [](std::uint8_t m) { return m != 0; });
  const std::vector<double> to_outside =
      squared_distance(mask, options.slice_axis, [](std::uint8_t m) { return m == 0; });
  ScalarField out(mask.dims, mask.voxel_to_world);
  for (std::size_t i = 0; i < out.size(); ++i)
    out.data[i] = static_cast<float>(mask.data[i] != 0 ? -std::sqrt(to_outside[i]) : std::sqrt(to_inside[i]));
  return out;
}

}  // namespace pm::geo
