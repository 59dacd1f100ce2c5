// Exact nearest-neighbour queries over nearly uniform point sets (surface samples), on a uniform
// grid rebuilt from scratch each optimisation step.
//
// Why not the KD-tree: the fit's inner loop rebuilds the structure over 5000 moving samples and
// answers ~15000 1-NN queries per iteration; a counting-sort grid builds in O(N + cells) and a
// query visits the few cells whose box can still beat the best distance, which is several times
// cheaper than a tree for samples spread evenly over a surface. Results are exact (the same
// neighbour a brute-force search returns; ties go to the lowest index), whatever the spacing.
//
// Queries far from the point set (farther than a few cells, e.g. early in a fit when the mesh and
// the target are still apart) would visit many empty cells; they are answered by a KD-tree over
// the same points instead, built at most once per grid and only when needed.
//
//   points  #P x 3, row-major (copied; the caller's matrix may change afterwards)
//   cell    edge length of a cell; by default about twice the mean sample spacing estimated from
//           the bounding box, capped so the grid has at most ~4 cells per point
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace pm::geo {

template <class T>
class PointGrid {
public:
  using Points = Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using Point = Eigen::Matrix<T, 1, 3>;

  PointGrid();
  // Throws InputError for an empty point set or non-finite coordinates.
  explicit PointGrid(const Points& points, double cell = 0.0);
  ~PointGrid();
  PointGrid(PointGrid&&) noexcept;
  PointGrid& operator=(PointGrid&&) noexcept;
  void build(const Points& points, double cell = 0.0);

  struct Hit {
    int index = -1;   // row of the nearest point in the build matrix
    T squared = 0;    // its squared distance
  };
  Hit nearest(const Point& q) const;
  // The same, but giving up (index -1) once the search would leave a block of (2 r + 1)^3 cells.
  Hit nearest_within_rings(const Point& q, int max_ring) const;

  // Nearest point of every query row, in parallel (deterministic). `index` and `squared` are
  // resized to #Q.
  void nearest_all(const Points& queries, std::vector<int>& index, std::vector<T>& squared) const;

  int size() const { return static_cast<int>(order_.size()); }
  double cell_size() const { return h_; }

private:
  struct Fallback;
  const Fallback& fallback() const;
  T squared_distance(int index, const Point& q) const;
  long cell_of(const Point& q, int& cx, int& cy, int& cz) const;
  double h_ = 1;
  Eigen::Matrix<T, 1, 3> origin_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int> start_;  // cell c holds sorted points [start_[c], start_[c+1])
  std::vector<int> order_;  // sorted position -> original row
  Points sorted_;           // coordinates in cell order
  Points points_;           // coordinates in build order (for the fallback tree)
  mutable std::unique_ptr<Fallback> fallback_;
};

}  // namespace pm::geo
