// Rays from one point against a closed surface: where each ray leaves the surface for the last
// time. For a surface that is star-shaped about the origin, that is the one point of the surface
// in the ray's direction, so casting a template's vertices outwards from an organ's centroid puts
// them on the organ's surface (recon/hot_start.h, HotStartBase::cast).
//
// Exact: every triangle is filed in each cell of a uniform grid that its bounding box touches, and
// a ray visits every cell it passes through (3D DDA, Amanatides & Woo 1987), testing each triangle
// once (Moller & Trumbore 1997); the result is the one a test against every triangle gives.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace pm::geo {

// For each row d of `directions` (non-zero, any length): the largest distance t > 0 such that
// origin + t d / |d| lies on a triangle of `surface` (mesh units), or -1 where the ray meets no
// triangle. Throws InputError for a surface without triangles, a zero or non-finite direction or
// a non-finite origin.
std::vector<double> last_crossings(const Mesh& surface, const Eigen::Vector3d& origin, const MatX3d& directions);

}  // namespace pm::geo
