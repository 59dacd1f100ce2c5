// Pairs of faces of one mesh that intersect (METHOD.md §6: Gmsh rejects such a surface with
// "Invalid boundary mesh", so find it first).
//
//   V  #V x 3 positions, F  #F x 3 indices in [0, #V) (InputError otherwise).
// Contact counts as intersection (closed triangles), except the contact every mesh has: two
// faces that share one vertex intersect only if they meet somewhere besides it; two faces that
// share an edge intersect only if they are coplanar and overlap (folded onto each other). Two
// faces on the same three vertices always intersect. Faces with a repeated index or zero area
// are skipped (mesh_checks reports them as degenerate).
//
// Near-touching is decided with a tolerance of 1e-10 x the size of the pair's bounding box, so
// contacts closer than that count as contacts.
//
// Acceleration: a uniform grid over the face bounding boxes; each candidate pair is tested once
// (in the grid cell holding the low corner of the two boxes' overlap). Parallel over faces;
// the output does not depend on the thread count.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

// Pairs (f, g), f < g, sorted lexicographically.
std::vector<std::array<int, 2>> self_intersections(const Mesh& mesh);

// Do the closed triangles (p0, p1, p2) and (q0, q1, q2) intersect? No shared-vertex rule here:
// triangles that only touch intersect. Degenerate (zero-area) triangles return false.
bool triangles_intersect(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                         const Eigen::Vector3d& p2, const Eigen::Vector3d& q0,
                         const Eigen::Vector3d& q1, const Eigen::Vector3d& q2);

// The mesh rule above for faces f and g of `mesh` (f != g), without the grid: what
// self_intersections tests for every candidate pair. Exposed for the naive reference in tests.
bool faces_intersect(const Mesh& mesh, int f, int g);

}  // namespace pm::geo
