// Surface preparation before Gmsh: better triangles, same shape (within a tolerance).
//
//   mesh.V  #V x 3 (mm), mesh.F  #F x 3, CCW seen from outside; closed, manifold (tet_mesh.h).
//
// The input must be valid (tet_mesh.h checks it first: a self-intersecting surface is refused,
// not repaired here; the fit untangles its own results, geometry/untangle.h). Two methods:
//
// SurfacePrepMethod::remesh (default): isotropic remeshing onto the input surface
// (geometry/remesh.h): split / collapse / valence flips / tangential relaxation / projection onto
// the input. The vertex count changes (by default it stays about the same) and so does the
// connectivity; the surface stays closed, manifold, genus 0, outward.
//
// SurfacePrepMethod::relax (the earlier preparation): each iteration does
//   1. edge flips: edge (a, b) of faces (a, b, c), (b, a, d) becomes (c, d) when the two faces
//      are nearly coplanar (normals within flip_max_dihedral_deg), the smallest angle of the two
//      triangles grows, c-d is not an edge yet and a, b keep >= 4 neighbours;
//   2. tangential relaxation: every vertex moves by relax_step times the offset to the
//      area-weighted centroid of its one-ring's face centroids, with the normal part of the offset
//      removed, then is projected back onto the INPUT surface (closest point), so vertices never
//      leave it. Jacobi update (all from the
//      previous positions), in parallel, deterministic.
// The vertex count and the connectivity class are kept (closed, manifold, genus 0, outward).
//
// Shape tolerance: the result is accepted only when its sampled Hausdorff distance to the input
// (vertices, edge midpoints and face centroids of each surface to the other, exact closest
// points; geo::sampled_distance) is <= max_hausdorff and it is FE-ready (geo::check_mesh).
// A remeshing beyond max_hausdorff (the isotropic triangles cut off a thin tip or a spike) is
// first redone with the input vertices left farther than max_hausdorff / 2 pinned in place
// (geo::RemeshOptions::feature_tolerance; HRA rectum fit of tests/recon/test_tetra_improve.cpp:
// Hausdorff 3.04 mm -> 1.43 mm, min angle 27 deg, SICN min 0.45). Otherwise (and when the remeshing refuses the input, e.g. genus > 0) the input is returned
// unchanged and report.reverted is set; the distances then describe the refused result. So the
// result is the input or FE-ready.
// Throws InputError on an empty mesh, a bad index or options out of range.
#pragma once

#include "geometry/mesh.h"
#include "geometry/remesh.h"

namespace pm::tetra {

enum class SurfacePrepMethod { remesh, relax };

struct SurfacePrepOptions {
  SurfacePrepMethod method = SurfacePrepMethod::remesh;
  double max_hausdorff = 3.0;  // mm, shape tolerance (> 0); see docs/tetra.md for the measured figures
  geo::RemeshOptions remesh;   // method remesh
  // method relax:
  int iterations = 8;
  double relax_step = 0.6;              // 0..1
  double flip_max_dihedral_deg = 12.0;  // flips only across nearly flat edges
};

struct SurfacePrepReport {
  SurfacePrepMethod method = SurfacePrepMethod::remesh;
  int vertices_before = 0, vertices_after = 0;
  int flips = 0, splits = 0, collapses = 0;
  double target_edge_length = 0.0;                                // remesh: L (mm)
  double min_angle_before_deg = 0.0, min_angle_after_deg = 0.0;  // smallest triangle angle
  double distance_to_input = 0.0, distance_from_input = 0.0;      // one-sided, sampled (mm)
  double hausdorff = 0.0;         // max of the two (mm)
  double mean_distance = 0.0;     // mean of the two sides' mean sampled distances (mm)
  double volume_change = 0.0;     // relative, (after - before) / before
  bool reverted = false;          // the input was kept (not FE-ready, or beyond max_hausdorff)
};

geo::Mesh prepare_surface(const geo::Mesh& mesh, const SurfacePrepOptions& options = {},
                          SurfacePrepReport* report = nullptr);

const char* to_string(SurfacePrepMethod method);

}  // namespace pm::tetra
