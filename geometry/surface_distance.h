// Exact point-to-surface distances to a triangle mesh through a bounding-volume hierarchy.
//
//   V  #V x 3, F  #F x 3 (any orientation; need not be closed)
//   closest(q)  the nearest point of the surface to q, the face it lies on and the distance
// Built once per surface (median splits on the longest axis, deterministic); queries are
// branch-and-bound and read-only, so batches run in parallel.
#pragma once

#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

struct ClosestPoint {
  Eigen::Vector3d point;
  int face = -1;
  double squared = 0;  // squared distance to the query
};

// Closest point of triangle (a, b, c) to p (handles degenerate triangles).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);

class SurfaceDistance {
public:
  // Throws InputError if the mesh has no faces or an index is out of range.
  SurfaceDistance(const MatX3d& V, const MatX3i& F);

  ClosestPoint closest(const Eigen::Vector3d& q) const;
  // Distances (not squared) of every query row, in parallel.
  Eigen::VectorXd distances(const MatX3d& queries) const;

private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int begin = 0, end = 0;     // faces order_[begin, end) for a leaf
  };
  int build(int begin, int end);
  MatX3d V_;
  MatX3i F_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  std::vector<Eigen::Vector3d> centroid_;
};

}  // namespace pm::geo
