#include "recon/evaluate/placement.h"

#include "common/error.h"
#include "common/rng.h"
#include "recon/phantom/mri_grid.h"
#include "recon/phantom/rasterize.h"

namespace pm::eval {

geo::LabelMap placement_label_map(const std::vector<const geo::Mesh*>& truths, const std::vector<int>& labels,
                                  int placement, int scan_index, std::uint64_t seed) {
  if (placement < 1) throw InputError("placement: re-rasterised placements are numbered from 1");
  if (truths.empty()) throw InputError("placement: no true surface to rasterise");
  Rng rng = Rng(seed).split(static_cast<std::uint64_t>(scan_index)).split(static_cast<std::uint64_t>(placement));
  Rng unused(0);  // axis-aligned grid: sagittal_mri_grid draws nothing
  phantom::ImageGrid grid = phantom::sagittal_mri_grid(truths, phantom::SagittalMriOptions{}, unused);
  // Shift the grid by a fraction of a voxel along each of its axes (the columns of the affine).
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int axis = 0; axis < 3; ++axis) shift += rng.uniform(-0.5, 0.5) * grid.voxel_to_world.block<3, 1>(0, axis);
  grid.voxel_to_world.block<3, 1>(0, 3) += shift;
  for (int r = 0; r < 3; ++r)  // as a NIfTI sform stores it (mri_grid.h)
    grid.voxel_to_world(r, 3) = static_cast<double>(static_cast<float>(grid.voxel_to_world(r, 3)));
  return phantom::rasterize(truths, labels, grid);
}

}  // namespace pm::eval
