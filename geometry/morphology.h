// Binary-mask morphology: connected components, keep-largest, cavity filling, closing, cropping.
//
// Masks are Volume<uint8_t> (geometry/image.h): any non-zero value is foreground; outputs hold
// 0/1. Voxels outside the image are background. Every function works on the foreground's bounding
// box (plus a margin), so its cost is O(box volume) (+ O(N) for output allocation), not O(N x
// neighbours); flood fills use an explicit queue (no recursion). Deterministic.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/image.h"

namespace pm::geo {

// six: voxels sharing a face; twenty_six: sharing a face, an edge or a corner.
enum class Connectivity { six, twenty_six };

// Half-open voxel index box [begin, end) per axis.
struct VoxelBox {
  std::array<int, 3> begin{0, 0, 0}, end{0, 0, 0};
  bool empty() const { return end[0] <= begin[0] || end[1] <= begin[1] || end[2] <= begin[2]; }
};

// Tight box around the foreground; empty box for an empty mask.
VoxelBox bounding_box(const Mask& mask);

struct Components {
  LabelMap labels;                  // 0 background, 1..count() components; same dims/affine as the mask
  std::vector<std::int64_t> sizes;  // sizes[c - 1] = voxels of component c
  int count() const { return static_cast<int>(sizes.size()); }
};

// Components are numbered in the order of their first voxel in i-fastest order.
Components connected_components(const Mask& mask, Connectivity connectivity);

struct KeepLargestReport {
  int num_components = 0;            // before
  std::int64_t voxels_kept = 0;
  std::int64_t voxels_removed = 0;   // foreground voxels of the other components
};
struct KeepLargestResult {
  Mask mask;
  KeepLargestReport report;
};

// The largest component (ties: the lowest-numbered one). An empty mask stays empty.
KeepLargestResult keep_largest_component(const Mask& mask, Connectivity connectivity);

struct FillReport {
  int num_cavities = 0;              // background components enclosed by the foreground
  std::int64_t voxels_filled = 0;
};
struct FillResult {
  Mask mask;
  FillReport report;
};

// Background voxels not connected to the image border become foreground, so that the boundary
// surface has no inner shells. `foreground` is the connectivity of the object; the background is
// flooded with the complementary one (26 -> 6, 6 -> 26), the pairing under which a digital surface
// separates inside from outside (no background leaks through a foreground edge or corner, and no
// cavity counts as enclosed when it touches the outside only diagonally). A tunnel through a ring
// reaches the border and is kept.
FillResult fill_cavities(const Mask& mask, Connectivity foreground);

enum class StructuringElement { ball, cross };  // cross: the axes only (6-neighbourhood for r = 1)
enum class RadiusUnit { voxels, mm };

struct ClosingOptions {
  double radius = 1.0;          // >= 0; 0 returns the mask unchanged
  RadiusUnit unit = RadiusUnit::voxels;  // mm: an ellipsoid in voxels for anisotropic spacing
  StructuringElement shape = StructuringElement::ball;
};

// Offsets (di, dj, dk) of the structuring element, sorted, origin included. With RadiusUnit::mm
// the voxel spacing is that of `mask` and an offset is kept when its length in mm is <= radius.
std::vector<std::array<int, 3>> structuring_offsets(const Mask& mask, const ClosingOptions& options);

// Dilation then erosion with the element, computed as if the image continued with background
// beyond its border (so the result contains the input and nothing is eroded at the border).
// Throws InputError for a negative or non-finite radius.
Mask close_mask(const Mask& mask, const ClosingOptions& options);

struct CropResult {
  Mask mask;                    // voxel_to_world updated: every kept voxel keeps its world position
  std::array<int, 3> origin{};  // index in the input of the cropped voxel (0, 0, 0); may be < 0
};

// Bounding box grown by `padding` voxels on every side; beyond the input it is filled with 0.
// Throws InputError for an empty mask or a negative padding.
CropResult crop_to_bounding_box(const Mask& mask, int padding);

}  // namespace pm::geo
