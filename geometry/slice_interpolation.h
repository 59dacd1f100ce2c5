// Shape-based interpolation of a mask with thick slices (e.g. sagittal MRI, 5 mm between slice
// centres, 0.7 mm in-plane) into a signed-distance field on finer slices.
//
// Each slice orthogonal to the thick axis gets its own 2-D signed distance (mm, in-plane only,
// negative inside, zero halfway between inside and outside centres: see distance_transform.h).
// The field is linearly interpolated along the thick axis onto `factor` new slices per old
// spacing, so marching_cubes(field, 0) is the interpolated surface, with no 5 mm staircase.
//
// Caps: the output covers one old slice beyond each end of the volume (old index -1 .. n). Every
// slice with no inside voxel (those two extra ones, and empty slices of the mask) takes the
// value |S| of the nearest slice that has inside voxels (the lower one on a tie), so the surface
// closes with a flat cap halfway between the last organ slice and the next, as plain marching
// cubes on the mask would. A slice with no outside voxel has its infinite distances clamped to
// minus the slice diagonal. A mask with no inside voxel gives a field of +spacing everywhere
// (no surface).
//
// Output: ScalarField with dims[axis] = (n + 1) * factor + 1 and the other dims unchanged;
// voxel_to_world = mask affine * (new index m on the thick axis -> old index -1 + m / factor),
// so new slice (k + 1) * factor is old slice k exactly.
// Throws pm::InputError on a data size that does not match dims, axis not in -1..2, factor < 0,
// target_spacing_mm < 0, or an empty volume, and LimitError (common/limits.h) before any work
// when the output would hold more than max_voxels voxels (e.g. 0.01 mm pixels on 50 mm slices:
// 5000 new slices per gap).
#pragma once

#include "common/limits.h"
#include "geometry/image.h"

namespace pm::geo {

struct SliceInterpolationOptions {
  int axis = -1;                   // thick voxel axis; -1: the axis with the largest spacing
  int factor = 0;                  // new slices per old spacing; 0: from target_spacing_mm
  double target_spacing_mm = 0.0;  // 0: the smallest in-plane spacing
  double max_voxels = default_max_voxels;
};

ScalarField interpolate_slices(const Mask& mask, const SliceInterpolationOptions& options = {});

}  // namespace pm::geo
