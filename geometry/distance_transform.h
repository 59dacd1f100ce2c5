// Exact Euclidean distance transforms of a Mask, anisotropic spacing, in mm.
//
// Separable squared-distance transform (Felzenszwalb & Huttenlocher 2012): a 1-D lower envelope
// of parabolas along each axis in turn, parallel over lines. Distances are between voxel
// centres, measured with the spacing of each voxel axis (column norms of voxel_to_world; exact
// for orthogonal axes of any orientation, an approximation for a sheared affine).
//
//   distance_transform(mask)   D(v) = distance from voxel centre v to the nearest centre with
//                              mask != 0 (0 on those voxels); +inf everywhere if there is none.
//   signed_distance(mask)      S(v) = +distance to the nearest inside centre for outside voxels,
//                              -distance to the nearest outside centre for inside voxels.
//                              Between two axis-neighbours, one inside and one outside, S goes from
//                              -h to +h, so the zero level set of its linear interpolant lies
//                              halfway between the centres (where marching cubes on the mask puts
//                              its vertices). |S| therefore exceeds the distance to that halfway
//                              surface by about half a spacing. No inside voxel: +inf everywhere;
//                              no outside voxel: -inf everywhere.
// Options::slice_axis >= 0 restricts distances to each slice orthogonal to that axis (2-D
// transforms per slice; slices are independent).
// Output: ScalarField with the mask's dims and affine. Throws pm::InputError if data.size() does
// not match dims or slice_axis is not -1, 0, 1 or 2.
#pragma once

#include "geometry/image.h"

namespace pm::geo {

struct DistanceOptions {
  int slice_axis = -1;  // -1: full 3-D distances; 0, 1, 2: within slices orthogonal to that axis
};

ScalarField distance_transform(const Mask& mask, const DistanceOptions& options = {});
ScalarField signed_distance(const Mask& mask, const DistanceOptions& options = {});

}  // namespace pm::geo
