#include "recon/phantom/mri_grid.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include <Eigen/Dense>

#include "common/error.h"

namespace pm::phantom {

ImageGrid sagittal_mri_grid(const std::vector<const geo::Mesh*>& meshes, const SagittalMriOptions& o, Rng& rng) {
  if (o.matrix_i < 1 || o.matrix_j < 1 || !(o.fov_mm > 0) || !(o.slice_spacing_mm > 0) || o.margin_slices < 0 ||
      !(o.max_obliquity_deg >= 0 && o.max_obliquity_deg <= 45) || !(o.slice_phase >= 0 && o.slice_phase < 1))
    throw InputError("sagittal MRI grid: bad options");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const geo::Mesh* m : meshes)
    for (Eigen::Index v = 0; v < m->V.rows(); ++v) {
      lo = lo.cwiseMin(m->V.row(v).transpose());
      hi = hi.cwiseMax(m->V.row(v).transpose());
    }
  if (!(lo.array() <= hi.array()).all()) throw InputError("sagittal MRI grid: no vertex to cover");
  if (!lo.allFinite() || !hi.allFinite()) throw InputError("sagittal MRI grid: a vertex is not finite");
  const Eigen::Vector3d centre = 0.5 * (lo + hi);

  // Directions of i, j, k in world RAS+: posterior, inferior, left.
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = -Eigen::Vector3d::UnitX();
  if (o.max_obliquity_deg > 0.0) {
    Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
    if (axis.norm() < 1e-9) axis = Eigen::Vector3d::UnitZ();
    const double angle = rng.uniform(0.0, o.max_obliquity_deg) * std::numbers::pi / 180.0;
    R = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix() * R;
  }
  const double dx = o.fov_mm / o.matrix_i;
  const Eigen::Vector3d spacing(dx, dx, o.slice_spacing_mm);

  // Extent of the meshes along each voxel axis, relative to the centre.
  Eigen::Vector3d tlo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), thi = -tlo;
  for (const geo::Mesh* m : meshes)
    for (Eigen::Index v = 0; v < m->V.rows(); ++v) {
      const Eigen::Vector3d t = R.transpose() * (m->V.row(v).transpose() - centre);
      tlo = tlo.cwiseMin(t);
      thi = thi.cwiseMax(t);
    }
  const Eigen::Vector3d mid = 0.5 * (tlo + thi);
  const std::array<int, 2> matrix{o.matrix_i, o.matrix_j};
  for (int a = 0; a < 2; ++a)
    if (!(thi[a] - tlo[a] <= (matrix[a] - 1) * dx)) {
      char text[160];
      std::snprintf(text, sizeof text, "sagittal MRI grid: the meshes (%.4g mm) do not fit the in-plane field of view (%.4g mm)",
                    thi[a] - tlo[a], matrix[a] * dx);
      throw InputError(text);
    }
  const double slice_count = std::floor((thi[2] - tlo[2]) / o.slice_spacing_mm) + 1 + 2 * o.margin_slices;
  char what[128];
  std::snprintf(what, sizeof what, "sagittal MRI grid: %.4g mm of slices (%.4g x %d x %d) would make",
                thi[2] - tlo[2], slice_count, o.matrix_i, o.matrix_j);
  check_limit(slice_count * o.matrix_i * o.matrix_j, o.max_voxels, limit_voxels, what, "voxels");
  const int slices = static_cast<int>(slice_count);

  ImageGrid g;
  g.dims = {o.matrix_i, o.matrix_j, slices};
  const Eigen::Vector3d half((o.matrix_i - 1) / 2.0, (o.matrix_j - 1) / 2.0, (slices - 1) / 2.0);
  const Eigen::Vector3d first = mid - spacing.cwiseProduct(half) + Eigen::Vector3d(0, 0, o.slice_phase * o.slice_spacing_mm);
  g.voxel_to_world.topLeftCorner<3, 3>() = R * spacing.asDiagonal();
  g.voxel_to_world.block<3, 1>(0, 3) = centre + R * first;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) g.voxel_to_world(r, c) = static_cast<double>(static_cast<float>(g.voxel_to_world(r, c)));
  return g;
}

}  // namespace pm::phantom
