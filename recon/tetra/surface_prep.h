// Surface preparation before Gmsh: better triangles, same shape (within a tolerance).
//
//   mesh.V  #V x 3 (mm), mesh.F  #F x 3, CCW seen from outside; closed, manifold (tet_mesh.h).
//
// The input must be valid (tet_mesh.h checks it first: a self-intersecting surface is refused,
// not repaired here; the fit untangles its own results, geometry/untangle.h). Each iteration does
//   1. edge flips: edge (a, b) of faces (a, b, c), (b, a, d) becomes (c, d) when the two faces
//      are nearly coplanar (normals within flip_max_dihedral_deg), the smallest angle of the two
//      triangles grows, c-d is not an edge yet and a, b keep >= 4 neighbours;
//   2. tangential relaxation: every vertex moves by relax_step times the offset to the
//      area-weighted centroid of its one-ring's face centroids, with the normal part of the offset
//      removed, then is projected back onto the INPUT surface (closest point), so vertices never
//      leave it. Jacobi update (all from the
//      previous positions), in parallel, deterministic.
// The vertex count and the connectivity class are kept (closed, manifold, genus 0, outward).
// If the result is not FE-ready (geo::check_mesh) while the input is, the input is returned
// unchanged and report.reverted is set. Throws InputError on an empty mesh or a bad index.
#pragma once

#include "geometry/mesh.h"

namespace pm::tetra {

struct SurfacePrepOptions {
  int iterations = 8;
  double relax_step = 0.6;              // 0..1
  double flip_max_dihedral_deg = 12.0;  // flips only across nearly flat edges
};

struct SurfacePrepReport {
  int flips = 0;
  double min_angle_before_deg = 0.0, min_angle_after_deg = 0.0;  // smallest triangle angle
  double max_displacement = 0.0;  // largest vertex move (mm)
  double hausdorff = 0.0;         // symmetric, over vertices of each side to the other surface (mm)
  double volume_change = 0.0;     // relative, (after - before) / before
  bool reverted = false;
};

geo::Mesh prepare_surface(const geo::Mesh& mesh, const SurfacePrepOptions& options = {},
                          SurfacePrepReport* report = nullptr);

// Smallest interior angle (degrees) over all triangles (0 for a degenerate one).
double min_triangle_angle_deg(const geo::Mesh& mesh);

}  // namespace pm::tetra
