// The voxel grid of a sagittal T2 pelvic MRI (METHOD.md §2, paper §2.1), placed around meshes.
//
// Voxel axes (before any obliquity):
//   i  anterior -> posterior, matrix_i voxels (344), spacing fov_mm / matrix_i (240/344 mm)
//   j  superior -> inferior,  matrix_j voxels (262), same spacing (in-plane pixels are square)
//   k  right -> left (slices), slice_spacing_mm (5 mm = 4 mm slice + 1 mm gap)
// i.e. orientation code "PIL" (geo::orientation_code). The label map samples the full 5 mm
// between slice centres (the 1 mm gap is not modelled: a mask on this grid is what a
// segmentation of such a series gives).
// Placement: the grid is centred on the meshes' extent along its own axes; the slices cover the
// extent along k plus margin_slices on each side. slice_phase in [0, 1) then shifts the slices
// along k by that fraction of the slice spacing (where the slices cut the anatomy).
// Obliquity: a rotation by an angle uniform in [0, max_obliquity_deg] about a random axis,
// applied to the voxel axes about the box centre (drawn from `rng` only when max > 0).
// The affine is rounded to float, as a NIfTI sform stores it, so the grid written to disk is
// exactly the grid rasterised.
// Throws InputError if there is no vertex, a coordinate is not finite, or the meshes do not fit the
// in-plane field of view, and LimitError when the slices would make more than max_voxels voxels.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "common/limits.h"
#include "common/rng.h"
#include "geometry/mesh.h"

namespace pm::phantom {

struct SagittalMriOptions {
  int matrix_i = 344;
  int matrix_j = 262;
  double fov_mm = 240.0;           // along i
  double slice_spacing_mm = 5.0;   // between slice centres
  int margin_slices = 2;
  double max_obliquity_deg = 0.0;  // 0: axis-aligned
  double slice_phase = 0.0;        // in [0, 1): shift of the slices, in slice spacings
  double max_voxels = default_max_voxels;  // of the grid (LimitError beyond: meshes far too long)
};

struct ImageGrid {
  std::array<int, 3> dims{0, 0, 0};
  Eigen::Matrix4d voxel_to_world = Eigen::Matrix4d::Identity();
};

ImageGrid sagittal_mri_grid(const std::vector<const geo::Mesh*>& meshes, const SagittalMriOptions& options, Rng& rng);

}  // namespace pm::phantom
