// Organ mask -> initial surface (the first step of ../shared/METHOD.md §1): select the label(s),
// clean the mask, and extract a closed surface in world mm by marching cubes, either directly on
// the voxels or on the shape-based slice interpolation of the mask.
//
// Cleaning, each step reported:
//   * several 6-connected components (marching cubes joins voxels through faces only): the
//     largest is kept, or InputError under `strict`;
//   * enclosed cavities: filled (the surface would otherwise have inner shells);
//   * a mask touching the image border: a warning (the organ is probably cut by the field of view).
// Throws InputError naming `source` when the label is absent, the mask is empty, or the organ is
// too small to reconstruct (fewer than `min_voxels` voxels).
#pragma once

#include <string>
#include <vector>

#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::recon {

enum class SurfaceMethod { marching_cubes, slice_interpolation };

struct InitialSurfaceOptions {
  SurfaceMethod method = SurfaceMethod::marching_cubes;
  int interpolation_factor = 0;  // new slices per thick slice; 0: about isotropic
  bool strict = false;           // fail instead of keeping the largest of several components
  int min_voxels = 8;
};

struct InitialSurface {
  geo::Mask mask;  // the cleaned mask, cropped to the organ's bounding box + 2 voxels (same world grid)
  geo::Mesh mesh;  // closed surface in world mm (outward)
  int components = 0;                 // 6-connected components before cleaning
  std::int64_t voxels_removed = 0;    // in the components that were dropped
  int cavities_filled = 0;
  std::int64_t voxels_filled = 0;
  bool touches_border = false;
  std::vector<std::string> warnings;  // one line each, for stderr and the JSON summary
};

InitialSurface initial_surface(const geo::LabelMap& labels, const std::vector<int>& selected, const std::string& source,
                               const InitialSurfaceOptions& options = {});

// The same from a binary mask (e.g. a single-organ file).
InitialSurface initial_surface(const geo::Mask& mask, const std::string& source, const InitialSurfaceOptions& options = {});

}  // namespace pm::recon
