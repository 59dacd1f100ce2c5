// Inside/outside of a closed triangle surface: the generalized winding number at query points
// (the exact reference, O(#Q #F)), and fast voxelisation by scanline crossing parity.
//
//   V  #V x 3 positions, F  #F x 3 indices, counter-clockwise seen from outside, closed.
//
// winding_number: w(q) = (1 / 4 pi) sum_f solid angle of face f seen from q (Van Oosterom and
//   Strackee). For a closed, outward-oriented surface w = 1 inside, 0 outside (up to rounding);
//   inside means w > 0.5. Inward orientation flips the sign. On the surface w is ~0.5.
//
// voxelize: labels a voxel 1 when its centre is inside. Computed in voxel index space (the mesh
//   mapped through the inverse of voxel_to_world, so any invertible affine works): one ray per
//   grid row along the voxel i axis, crossing positions collected per row and sorted, a point
//   inside iff an odd number of crossings lies at smaller i. Rays through vertices or edges are
//   decided by a symbolic perturbation of the ray in (j, k) with edge signs computed once per
//   undirected edge, so every ray meets a closed surface an even number of times (watertight).
//   Cost O(#F * rows the face spans + cells). Orientation does not matter (parity).
//   With supersample s > 1 each voxel is sampled at s x s x s sub-voxel centres and labelled 1
//   when the inside fraction is >= 0.5 (partial volume).
// Throws InputError on an empty mesh, an index out of range, dims < 1, a singular affine or
// supersample outside [1, 16]. An open surface gives a deterministic but meaningless result.
#pragma once

#include <array>

#include <Eigen/Core>

#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::geo {

// queries #Q x 3 -> #Q winding numbers.
Eigen::VectorXd winding_number(const MatX3d& V, const MatX3i& F, const MatX3d& queries);

struct VoxelizeOptions {
  int supersample = 1;  // s: s^3 inside tests per voxel
};

Mask voxelize(const Mesh& mesh, std::array<int, 3> dims, const Eigen::Matrix4d& voxel_to_world,
              const VoxelizeOptions& options = {});

}  // namespace pm::geo
