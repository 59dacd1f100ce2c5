// Organ mask -> initial surface (the first step of ../shared/METHOD.md §1): select the label(s),
// clean the mask, and extract a closed surface in world mm by marching cubes, either directly on
// the voxels or on the shape-based slice interpolation of the mask.
//
// Cleaning, each step reported:
//   * several 6-connected components (marching cubes joins voxels through faces only): the
//     largest is kept with every part within `bridge_gap_mm` of it (a thin part that thick slices
//     cut off: the organ is one piece, and the fit's template bridges the gap; the initial
//     surface itself is the largest part's), the others are dropped; InputError under `strict`;
//   * enclosed cavities: filled (the surface would otherwise have inner shells);
//   * a mask touching the image border: a warning (the organ is probably cut by the field of view);
//   * handles (genus > 0: thin bridges or tunnels): the mask is opened or closed with the smallest
//     ball that gives a genus-0 surface; the cleaned, unrepaired mask is what `mask` returns.
// Throws InputError naming `source` when a selected label is 0 (the background) or absent, the mask
// is empty, or the organ is too small to reconstruct (fewer than `min_voxels` voxels), and
// LimitError naming it when the slice interpolation would exceed max_voxels.
#pragma once

#include <string>
#include <vector>

#include "common/limits.h"
#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::recon {

enum class SurfaceMethod { marching_cubes, slice_interpolation };

struct InitialSurfaceOptions {
  SurfaceMethod method = SurfaceMethod::marching_cubes;
  int interpolation_factor = 0;  // new slices per thick slice; 0: about isotropic
  bool strict = false;           // fail instead of keeping the largest of several components
  double bridge_gap_mm = 0.0;    // parts kept within this distance (voxel centres); 0: 1.5 x the largest spacing, < 0: none
  bool remove_handles = true;    // open or close the mask (balls of 1..3 voxels) until genus 0
  int min_voxels = 8;
  double max_voxels = default_max_voxels;  // of the slice interpolation's field (LimitError beyond)
};

struct InitialSurface {
  geo::Mask mask;  // the cleaned mask, cropped to the organ's bounding box + 5 voxels (same world grid)
  geo::Mesh mesh;  // closed surface in world mm (outward)
  int components = 0;                 // 6-connected components before cleaning
  int components_bridged = 0;         // parts kept besides the largest (within bridge_gap_mm)
  std::int64_t voxels_removed = 0;    // in the components that were dropped
  int cavities_filled = 0;
  std::int64_t voxels_filled = 0;
  bool touches_border = false;
  std::string handle_repair;                // "closing" or "opening" when handles were removed
  double handle_repair_radius = 0;          // its ball radius ...
  std::string handle_repair_unit;           // ... in "voxels" or "mm"
  std::int64_t voxels_changed_by_repair = 0;
  std::vector<std::string> warnings;  // one line each, for stderr and the JSON summary
};

InitialSurface initial_surface(const geo::LabelMap& labels, const std::vector<int>& selected, const std::string& source,
                               const InitialSurfaceOptions& options = {});

// The same from a binary mask (e.g. a single-organ file).
InitialSurface initial_surface(const geo::Mask& mask, const std::string& source, const InitialSurfaceOptions& options = {});

}  // namespace pm::recon
