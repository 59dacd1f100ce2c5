// Slice placements (`pelvimesh evaluate --placements K`): how much a result depends on where the
// MRI slices happen to fall (issue #18: the same uterus gave 0.37 or 0.50 mm with another phase).
//
// Placement 0 is the scan's own label map. Placement p > 0 re-rasterises the scan's true surfaces
// (recon/phantom/rasterize.h, partial volume, the labels of the scan) on the sagittal MRI grid of
// recon/phantom/mri_grid.h moved by a random phase: uniform in [-1/2, 1/2) of the 5 mm slice
// spacing along the slice axis and of a pixel along each in-plane axis, drawn from a stream of
// (seed, scan index, p) only. Placements > 0 are noise-free (no segmentation noise).
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::eval {

// truths[m] gets labels[m]. Throws InputError for placement < 1 or an empty list.
geo::LabelMap placement_label_map(const std::vector<const geo::Mesh*>& truths, const std::vector<int>& labels,
                                  int placement, int scan_index, std::uint64_t seed);

}  // namespace pm::eval
