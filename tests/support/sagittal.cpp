#include "tests/support/sagittal.h"

#include <cmath>

#include "geometry/inside.h"

namespace pm::test {

geo::Mask sagittal_mask(const geo::Mesh& mesh, double slice_mm, double inplane_mm, double margin_mm, int supersample) {
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff().array() - margin_mm;
  const Eigen::RowVector3d hi = mesh.V.colwise().maxCoeff().array() + margin_mm;
  // Voxel axes: i along world Y, j along world Z (in-plane), k along world X (slices).
  Eigen::Matrix4d affine = Eigen::Matrix4d::Zero();
  affine(1, 0) = inplane_mm;
  affine(2, 1) = inplane_mm;
  affine(0, 2) = slice_mm;
  affine(3, 3) = 1;
  affine.block<3, 1>(0, 3) = lo.transpose();
  const std::array<int, 3> dims{static_cast<int>(std::ceil((hi.y() - lo.y()) / inplane_mm)) + 1,
                                static_cast<int>(std::ceil((hi.z() - lo.z()) / inplane_mm)) + 1,
                                static_cast<int>(std::ceil((hi.x() - lo.x()) / slice_mm)) + 1};
  return geo::voxelize(mesh, dims, affine, {.supersample = supersample});
}

}  // namespace pm::test
