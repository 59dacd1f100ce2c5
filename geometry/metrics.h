// The paper's evaluation metrics (eq. 8-15) and the distance measures of ../shared/METHOD.md §5,
// exactly one implementation each. Plain Eigen, double precision; units are those of the input
// (evaluate in the canonical frame of the reference for canonical figures, in mm for mm).
#pragma once

#include <array>
#include <vector>

#include "common/rng.h"
#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::geo {

// Eq. 8 between point sets: mean_p min_q |p-q|^2 + mean_q min_p |q-p|^2 (exact nearest
// neighbours). Throws InputError if either set is empty.
double chamfer_distance(const MatX3d& P, const MatX3d& Q);

// Eq. 8 between surfaces with `samples` area-uniform points on each (seeded by rng).
double chamfer_distance(const Mesh& a, const Mesh& b, int samples, Rng& rng);

// Point-to-surface distances between two surfaces, from `samples` area-uniform points on each:
// mean over both directions (mean symmetric surface distance), HD95 = the larger of the two
// directed 95th percentiles, and the maximum sampled distance.
struct SurfaceDistances {
  double mean_a_to_b = 0, mean_b_to_a = 0;
  double mean_symmetric = 0;
  double hd95 = 0;
  double max = 0;
};
SurfaceDistances surface_distances(const Mesh& a, const Mesh& b, int samples, Rng& rng);

// DSC (eq. 9) of two closed surfaces voxelised (voxel-centre inside test) on a grid^3 lattice
// over the cube that holds the union of their bounding boxes.
double dice_on_grid(const Mesh& a, const Mesh& b, int grid = 64);
// DSC of two masks of equal dims (1 when both are empty).
double dice(const Mask& a, const Mask& b);
// DSC between a closed surface voxelised on the mask's own grid and the mask (native DSC).
double dice_against_mask(const Mesh& mesh, const Mask& mask);

// Eq. 10: mean over interior edges of 1 - cos(angle between the two face normals).
double normal_consistency(const Mesh& mesh);
// Eq. 11-12 as a mean over vertices (METHOD.md §4): |delta'_p - delta_p|^2, delta the uniform
// Laplacian coordinate of `before` and `after` (same connectivity F).
double laplacian_smoothing(const MatX3d& before, const MatX3d& after, const MatX3i& F);
// Eq. 13 as a mean over directed edges of the squared edge length.
double edge_length_consistency(const Mesh& mesh);

// Percentage (0-100) of the faces that intersect at least one other face of the same mesh, by
// self_intersection.h's rule (shared vertices and edges are not intersections): the measure
// CorticalFlow and CortexODE report. 0 for an empty or intersection-free mesh.
double self_intersecting_face_percent(const Mesh& mesh);
// The same from the pairs already found (self_intersections(mesh), e.g. MeshReport's) and #F.
double self_intersecting_face_percent(const std::vector<std::array<int, 2>>& pairs, int faces);

// Relative volume error (|vol(a) - vol(b)| / vol(b)) of closed surfaces.
double volume_error(const Mesh& a, const Mesh& reference);

struct TriangleQuality {
  double min_angle_deg = 0;   // smallest interior angle of any triangle
  double mean_min_angle_deg = 0;
  int below_10_deg = 0;       // triangles whose smallest angle is below 10 / 20 degrees
  int below_20_deg = 0;
};
TriangleQuality triangle_quality(const Mesh& mesh);

// Eq. 14-15. One row per method; lower is better for CD, NC, ELC, LS, higher for DSC.
struct MetricRow {
  double cd = 0, dsc = 0, nc = 0, elc = 0, ls = 0;
};
struct NormalizedScores {
  double cd = 0, dsc = 0, nc = 0, elc = 0, ls = 0;  // percent, best method = 100
  double overall = 0;                               // 0.35 CD + 0.35 DSC + 0.1 (NC + ELC + LS)
};
// A metric that is 0 for the best method (e.g. LS of an undeformed mesh) scores 100 for every
// method with value 0 and 0 for the others (the ratio is undefined), documented here.
std::vector<NormalizedScores> normalized_scores(const std::vector<MetricRow>& rows);

}  // namespace pm::geo
