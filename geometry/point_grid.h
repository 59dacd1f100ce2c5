// Exact nearest-neighbour queries over nearly uniform point sets (surface samples), on a uniform
// grid rebuilt from scratch each optimisation step.
//
// Why not the KD-tree: the fit's inner loop rebuilds the structure over 5000 moving samples and
// answers ~15000 1-NN queries per iteration; a counting-sort grid builds in O(N + cells) and a
// query visits the few cells whose box can still beat the best distance, which is several times
// cheaper than a tree for samples spread evenly over a surface. Results are exact (the same
// neighbour a brute-force search returns; ties go to the lowest index), whatever the spacing.
//
//   points  #P x 3, row-major (copied into cell order; the caller's matrix may change afterwards)
//   cell    edge length of a cell; by default about twice the mean sample spacing estimated from
//           the bounding box, capped so the grid has at most ~4 cells per point
#pragma once

#include <vector>

#include <Eigen/Core>

namespace pm::geo {

template <class T>
class PointGrid {
public:
  using Points = Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using Point = Eigen::Matrix<T, 1, 3>;

  PointGrid() = default;
  // Throws InputError for an empty point set or non-finite coordinates.
  explicit PointGrid(const Points& points, double cell = 0.0) { build(points, cell); }
  void build(const Points& points, double cell = 0.0);

  struct Hit {
    int index = -1;   // row of the nearest point in the build matrix
    T squared = 0;    // its squared distance
  };
  Hit nearest(const Point& q) const;

  // Nearest point of every query row, in parallel (deterministic). `index` and `squared` are
  // resized to #Q.
  void nearest_all(const Points& queries, std::vector<int>& index, std::vector<T>& squared) const;

  int size() const { return static_cast<int>(order_.size()); }
  double cell_size() const { return h_; }

private:
  long cell_of(const Point& q, int& cx, int& cy, int& cz) const;
  double h_ = 1;
  Eigen::Matrix<T, 1, 3> origin_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int> start_;  // cell c holds sorted points [start_[c], start_[c+1])
  std::vector<int> order_;  // sorted position -> original row
  Points sorted_;           // coordinates in cell order
};

}  // namespace pm::geo
