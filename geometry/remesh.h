// Isotropic remeshing of a closed surface onto itself (Botsch & Kobbelt 2004, "A remeshing
// approach to multiresolution modeling"): near-equilateral triangles of edge length ~L whose
// vertices all lie on the INPUT surface.
//
//   mesh.V  #V x 3 positions (mm), mesh.F  #F x 3, CCW seen from outside.
//   The input must be closed, edge- and vertex-manifold, consistently oriented, one component of
//   genus 0 (InputError otherwise, also on an empty mesh or an index out of range). Unreferenced
//   vertices are dropped.
//
// Each iteration, in this order (every pass walks the current edges sorted by (min, max) vertex,
// so the result is deterministic):
//   1. split every edge longer than 4/3 L at its midpoint (repeated until none is);
//   2. collapse every edge shorter than 4/5 L into its midpoint, refused when it would break the
//      link condition (the two endpoints share exactly the two opposite vertices; this keeps the
//      mesh manifold and of genus 0), leave a vertex of valence < 3, create an edge longer than
//      4/3 L, turn a face's normal by more than 90 degrees, or leave the old position of either
//      endpoint farther than collapse_tolerance from the new faces around the merged vertex;
//   3. flip edges that bring the valences of the four vertices involved toward 6 (4 on none),
//      only across nearly flat edges (dihedral < flip_max_dihedral_deg) and when neither new face
//      folds over;
//   4. tangential relaxation: each vertex moves toward the area-weighted centroid of its one-ring's
//      face centroids, with the normal part removed (Jacobi, in parallel);
//   5. projection of every vertex onto the input surface (exact closest point on the input
//      triangles, geometry/surface_distance.h).
// Features: a pinned input vertex is never collapsed away and never moves (an edge to it
// collapses into it). Rounds: after a remeshing, the input vertices farther than
// feature_tolerance from the result (tips of spikes and creases that the isotropic triangles cut
// off) are pinned and the remeshing starts again from the input, up to max_rounds in all.
// A final pass of Delaunay-like flips (an edge flips when the smallest angle of its two triangles
// grows, same flatness/fold tests) raises the smallest angles left by the valence flips.
// Self-intersection is not tested here (callers that need it run geo::check_mesh on the result).
#pragma once

#include "geometry/mesh.h"

namespace pm::geo {

struct RemeshOptions {
  double target_edge_length = 0.0;      // L (mm); 0: L for which an equilateral mesh of the input's
                                        // area has the input's vertex count, sqrt(2 A / (sqrt(3) #V))
  int iterations = 6;                   // >= 0
  double relax_step = 1.0;              // 0..1, fraction of the tangential offset moved
  double flip_max_dihedral_deg = 30.0;  // (0, 180]
  bool final_angle_flips = true;        // the Delaunay-like pass at the end
  double collapse_tolerance = 0.5;      // mm; 0: no limit
  double feature_tolerance = 0.0;       // mm; 0: one round, nothing pinned
  int max_rounds = 4;                   // >= 1
};

struct RemeshReport {
  int vertices_before = 0, vertices_after = 0;
  int splits = 0, collapses = 0, flips = 0;  // of the last round
  int pinned = 0;                             // input vertices kept in place (features)
  double target_edge_length = 0.0;                            // L used (mm)
  double min_angle_before_deg = 0.0, min_angle_after_deg = 0.0;  // smallest triangle angle
  // One-sided Hausdorff distances (mm) sampled at the vertices, edge midpoints and face centroids
  // of one surface, to the exact other surface.
  double distance_to_input = 0.0, distance_from_input = 0.0;
  double mean_distance = 0.0;  // mean of the two sides' mean sampled distances (mm)
  double hausdorff() const { return distance_to_input > distance_from_input ? distance_to_input : distance_from_input; }
};

Mesh remesh_isotropic(const Mesh& mesh, const RemeshOptions& options = {}, RemeshReport* report = nullptr);

// Smallest interior angle (degrees) over all triangles (0 for a degenerate one, 180 if no face).
double min_triangle_angle_deg(const Mesh& mesh);

// Largest and mean distance from the vertices, edge midpoints and face centroids of `from` to the
// surface `to` (exact closest points). Throws InputError if `to` has no faces.
struct SampledDistance {
  double max = 0.0, mean = 0.0;
};
SampledDistance sampled_distance(const Mesh& from, const Mesh& to);

}  // namespace pm::geo
