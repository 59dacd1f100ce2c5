#include "recon/train/augmentation.h"

#include <numbers>

#include <Eigen/Geometry>

#include "common/error.h"
#include "recon/phantom/rasterize.h"

namespace pm::recon::train {

Augmentation draw_augmentation(const Eigen::Vector3d& centre, const AugmentOptions& options, Rng& rng) {
  if (options.max_rotation_deg < 0 || options.max_scaling < 0 || options.max_scaling >= 1 || options.max_tilt_deg < 0)
    throw InputError("augmentation: rotation and tilt >= 0, scaling in [0, 1)");
  Augmentation a;
  a.centre = centre;
  Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
  if (axis.norm() < 1e-12) axis = Eigen::Vector3d::UnitZ();
  a.rotation_deg = rng.uniform(0.0, options.max_rotation_deg);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(a.rotation_deg * std::numbers::pi / 180.0, axis.normalized()).toRotationMatrix();
  for (int k = 0; k < 3; ++k) a.scaling[k] = 1.0 + rng.uniform(-options.max_scaling, options.max_scaling);
  a.A = R * a.scaling.asDiagonal();
  return a;
}

geo::MatX3d augmented_vertices(const Augmentation& a, const geo::MatX3d& V) {
  return ((V.rowwise() - a.centre.transpose()) * a.A.transpose()).rowwise() + a.centre.transpose();
}

geo::LabelMap augmented_label_map(const geo::Mesh& moved, const AugmentOptions& options, Rng& rng) {
  phantom::SagittalMriOptions mri = options.mri;
  mri.max_obliquity_deg = options.max_tilt_deg;
  phantom::ImageGrid grid = phantom::sagittal_mri_grid({&moved}, mri, rng);
  // Slice and pixel phase: shift the grid by a fraction of a voxel along each of its axes (the
  // margin slices keep the organ inside).
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int axis = 0; axis < 3; ++axis) shift += rng.uniform() * grid.voxel_to_world.block<3, 1>(0, axis);
  grid.voxel_to_world.block<3, 1>(0, 3) += shift;
  // Rounded to float as a NIfTI sform would store it (what mri_grid does), so the grid is one
  // that a file could hold.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) grid.voxel_to_world(r, c) = static_cast<double>(static_cast<float>(grid.voxel_to_world(r, c)));
  phantom::RasterizeOptions ro;
  ro.supersample = options.supersample;
  return phantom::rasterize({&moved}, {1}, grid, ro);
}

}  // namespace pm::recon::train
