#include "recon/phantom/implicit.h"

#include <cmath>
#include <limits>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/marching_cubes.h"

namespace pm::phantom {

geo::Mesh mesh_implicit(const Implicit& shape, double h) {
  if (!(h > 0.0)) throw InputError("mesh_implicit: grid spacing must be > 0");
  const Box b = shape.bounds();
  // Grid nodes on multiples of h, so that a translated shape samples a translated grid.
  const Eigen::Vector3d lo = ((b.min.array() / h).floor() - 2.0) * h;
  const Eigen::Vector3d hi = ((b.max.array() / h).ceil() + 2.0) * h;
  std::array<int, 3> dims{};
  double samples = 1.0;
  for (int a = 0; a < 3; ++a) {
    dims[a] = static_cast<int>(std::lround((hi[a] - lo[a]) / h)) + 1;
    samples *= dims[a];
  }
  if (samples > double(1 << 28)) throw InputError("mesh_implicit: grid too large");
  Eigen::Matrix4d affine = Eigen::Matrix4d::Identity();
  affine.topLeftCorner<3, 3>() *= h;
  affine.block<3, 1>(0, 3) = lo;
  geo::ScalarField field(dims, affine);
  // Coarse pass every 2 nodes; a fine node inside a coarse cell whose corners all lie further than
  // kLipschitz * half-diagonal from the surface (same sign) cannot be near a zero crossing, so it
  // takes the trilinear interpolation of the corners (same sign, no crossing for marching cubes).
  constexpr double kLipschitz = 3.0;
  const std::array<int, 3> cd{(dims[0] + 2) / 2 + 1, (dims[1] + 2) / 2 + 1, (dims[2] + 2) / 2 + 1};
  std::vector<float> coarse(static_cast<std::size_t>(cd[0]) * cd[1] * cd[2]);
  const auto cidx = [&](int i, int j, int k) { return i + static_cast<std::size_t>(cd[0]) * (j + static_cast<std::size_t>(cd[1]) * k); };
  parallel_for(cd[2], 2, [&](std::ptrdiff_t k0, std::ptrdiff_t k1) {
    for (int k = static_cast<int>(k0); k < k1; ++k)
      for (int j = 0; j < cd[1]; ++j)
        for (int i = 0; i < cd[0]; ++i)
          coarse[cidx(i, j, k)] = static_cast<float>(shape.value(lo + 2.0 * h * Eigen::Vector3d(i, j, k)));
  });
  const float margin = static_cast<float>(kLipschitz * std::sqrt(3.0) * h);
  parallel_for(dims[2], 4, [&](std::ptrdiff_t k0, std::ptrdiff_t k1) {
    for (int k = static_cast<int>(k0); k < k1; ++k)
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i) {
          const int ci = i / 2, cj = j / 2, ck = k / 2;
          float c[8];
          bool far = true;
          for (int n = 0; n < 8; ++n) {
            c[n] = coarse[cidx(ci + (n & 1), cj + ((n >> 1) & 1), ck + (n >> 2))];
            far = far && std::abs(c[n]) > margin && (c[n] > 0) == (c[0] > 0);
          }
          float v;
          if (far) {
            const float x = 0.5f * (i & 1), y = 0.5f * (j & 1), z = 0.5f * (k & 1);
            const float c00 = c[0] + x * (c[1] - c[0]), c10 = c[2] + x * (c[3] - c[2]);
            const float c01 = c[4] + x * (c[5] - c[4]), c11 = c[6] + x * (c[7] - c[6]);
            const float c0 = c00 + y * (c10 - c00), c1 = c01 + y * (c11 - c01);
            v = c0 + z * (c1 - c0);
          } else {
            v = static_cast<float>(shape.value(lo + h * Eigen::Vector3d(i, j, k)));
          }
          field.at(i, j, k) = v;
        }
  });
  geo::Mesh mesh = geo::marching_cubes(field, 0.0f);
  round_to_float(mesh.V);
  return mesh;
}

void round_to_float(geo::MatX3d& V) {
  for (Eigen::Index r = 0; r < V.rows(); ++r)
    for (int c = 0; c < 3; ++c) V(r, c) = static_cast<double>(static_cast<float>(V(r, c)));
}

double min_value_at_vertices(const Implicit& shape, const geo::Mesh& mesh, double reach) {
  Box b = shape.bounds();
  b.min.array() -= reach;
  b.max.array() += reach;
  double lowest = std::numeric_limits<double>::infinity();
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    const Eigen::Vector3d p = mesh.V.row(v).transpose();
    if ((p.array() < b.min.array()).any() || (p.array() > b.max.array()).any()) continue;
    lowest = std::min(lowest, shape.value(p));
  }
  return lowest;
}

}  // namespace pm::phantom
