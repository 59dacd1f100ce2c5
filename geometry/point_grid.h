// Exact nearest-neighbour queries over nearly uniform point sets (surface samples), on a uniform
// grid rebuilt from scratch each optimisation step.
//
// Why not the KD-tree: the fit's inner loop rebuilds the structure over 5000 moving samples and
// answers ~15000 1-NN queries per iteration; a counting-sort grid builds in O(N + cells) and a
// query reads a handful of short contiguous runs of points, several times cheaper than a tree for
// samples spread evenly over a surface. Results are exact (the neighbour a brute-force search
// returns, the squared distance computed in double; ties go to the lowest index), whatever the
// spacing and however far the query lies from the points.
//
// Layout: points are stored sorted by cell, x fastest, so the cells x0..x1 of one grid row (y, z)
// are one contiguous run. A query scans rows in Chebyshev rings around its own (y, z) and, in
// each row, only the x-span that can still beat the best distance found so far; it stops when the
// next ring's lower bound exceeds the best distance. A query far from the points (a cold start,
// where the template sphere is far from the organ) first takes its whole row, which bounds the
// distance, so it never walks the empty cells one by one.
//
// nearest_all groups the queries by cell and answers the queries of one cell together, one per
// SIMD lane, from the 3 x 3 x 3 block of cells around it: a lane's answer is final when its
// nearest block point is unambiguous in T and closer than the block's faces; other lanes (ties,
// far queries) take the single-query path below.
//
// Most queries (near the surface, inside the box) never reach the rings: they first scan the
// 2 x 2 x 2 block of cells nearest to them (up to four runs), with the distances computed in
// blocks of SIMD lanes in T as a filter, and in double for the few candidates within rounding of
// the minimum. The block holds every point closer than the query's distance to the block's
// faces; when the best distance is below that, the answer is final, otherwise the ring search
// continues from it.
//
//   points  #P x 3, row-major (copied into cell order; the caller's matrix may change afterwards)
//   cell    edge length of a cell; by default about 3 mean sample spacings, estimated from the
//           bounding box as for points on a surface, capped so the grid has at most ~8 cells per
//           point (volume or clustered sets stay exact, only slower)
#pragma once

#include <vector>

#include <Eigen/Core>

namespace pm::geo {

template <class T>
class PointGrid {
public:
  using Points = Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using PointsRef = Eigen::Ref<const Points>;  // binds any row-major #P x 3 matrix without a copy
  using Point = Eigen::Matrix<T, 1, 3>;

  PointGrid() = default;
  // Throws InputError for an empty point set or non-finite coordinates.
  explicit PointGrid(PointsRef points, double cell = 0.0) { build(points, cell); }
  void build(PointsRef points, double cell = 0.0);

  struct Hit {
    int index = -1;   // row of the nearest point in the build matrix
    T squared = 0;    // its squared distance (computed in double, then rounded to T)
  };
  // Throws InputError for a non-finite query.
  Hit nearest(const Point& q) const;

  // Nearest point of every query row, in parallel (deterministic: each query is independent).
  // `index` and `squared` are resized to #Q. Throws InputError for a non-finite query.
  void nearest_all(PointsRef queries, std::vector<int>& index, std::vector<T>& squared) const;

  int size() const { return static_cast<int>(order_.size()); }
  double cell_size() const { return h_; }

private:
  Hit search(const T* q) const;
  // best / best_index: the best point so far (squared distance in double, original row).
  bool search_block(const double* q, double& best, int& best_index) const;
  void search_rings(const double* q, double& best, int& best_index) const;
  // Up to one SIMD lane count of queries (rows `rows[0..count)` of `queries`) that share cell
  // `cell`, against its 3 x 3 x 3 block, one query per lane; the rest by search().
  void search_group(PointsRef queries, const int* rows, int count, int cell, std::vector<int>& index,
                    std::vector<T>& squared) const;
  double h_ = 1, inv_h_ = 1;
  double origin_[3] = {0, 0, 0};
  int n_[3] = {0, 0, 0};
  std::vector<int> start_;  // cell c = (z ny + y) nx + x holds sorted points [start_[c], start_[c+1])
  std::vector<int> order_;  // sorted position -> original row
  std::vector<T> xyz_;      // coordinates in cell order, 3 per point
  std::vector<T> x_, y_, z_;  // the same, one array per axis, padded for whole SIMD blocks
};

}  // namespace pm::geo
