// Test helper: voxelise a closed mesh the way a sagittal pelvic MRI samples anatomy (5 mm between
// slices along the mesh's X axis, 0.7 mm in-plane), with partial volume by supersampling.
#pragma once

#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::test {

// Grid over the mesh's bounding box plus `margin_mm`; slices along world X.
geo::Mask sagittal_mask(const geo::Mesh& mesh, double slice_mm = 5.0, double inplane_mm = 0.7, double margin_mm = 6.0,
                        int supersample = 3);

}  // namespace pm::test
