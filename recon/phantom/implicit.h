// Organ shapes as implicit functions in world mm, and their surfaces by marching cubes.
//
// An Implicit is negative inside, positive outside, zero on the surface, and roughly a distance
// in mm near the surface (not an exact signed distance). mesh_implicit samples it on a regular
// grid of spacing h over its bounds (plus two cells) and extracts the zero set with
// geo::marching_cubes, so the result is closed, 2-manifold and outward (see marching_cubes.h).
// The vertices are rounded to float, the precision of an STL file, so that the surface written
// to disk is exactly the surface every later step (volumes, rasterisation) used.
#pragma once

#include <Eigen/Core>

#include "geometry/mesh.h"
#include "geometry/mesh_measures.h"

namespace pm::phantom {

using Box = geo::BoundingBox;

class Implicit {
public:
  virtual ~Implicit() = default;
  virtual double value(const Eigen::Vector3d& p) const = 0;
  // A box that holds the whole inside (value < 0).
  virtual Box bounds() const = 0;
  // Moves the shape by t (mm).
  virtual void translate(const Eigen::Vector3d& t) = 0;
};

// Throws InputError if h <= 0 or the grid would exceed 2^28 samples.
geo::Mesh mesh_implicit(const Implicit& shape, double h);

// Rounds every coordinate to the nearest float (what an STL file stores), in place.
void round_to_float(geo::MatX3d& V);

// Smallest value of `shape` over the vertices of `mesh` that lie inside shape.bounds() grown by
// `reach` mm; +infinity when none does. Negative: a vertex of `mesh` is inside `shape`.
double min_value_at_vertices(const Implicit& shape, const geo::Mesh& mesh, double reach);

}  // namespace pm::phantom
