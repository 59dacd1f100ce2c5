// Closed meshes -> a label map on a given grid: each mesh voxelised with partial volume
// (geo::voxelize, s^3 sub-voxel samples, label where the mesh fills >= 50% of the voxel).
//
// meshes[m] gets labels[m] (> 0). Where two meshes claim a voxel (only possible when they touch
// or overlap) the earlier in the list wins. Each mesh is voxelised on the sub-grid around its
// bounding box (one voxel of margin), which gives the same labels as the whole grid.
// Throws InputError on a size mismatch, a label <= 0, dims < 1 or an empty mesh.
#pragma once

#include <string>
#include <vector>

#include "geometry/image.h"
#include "geometry/mesh.h"
#include "recon/phantom/mri_grid.h"

namespace pm::phantom {

struct RasterizeOptions {
  int supersample = 5;  // s in [1, 16]; odd, so that no voxel is a 50 % tie
};

// "1,2,3" -> {1, 2, 3}; each label in [1, 32767]. Throws InputError naming `what` otherwise.
std::vector<int> parse_label_list(const std::string& text, const std::string& what);

geo::LabelMap rasterize(const std::vector<const geo::Mesh*>& meshes, const std::vector<int>& labels,
                        const ImageGrid& grid, const RasterizeOptions& options = {});

}  // namespace pm::phantom
