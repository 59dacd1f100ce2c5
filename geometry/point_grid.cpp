#include "geometry/point_grid.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/kdtree.h"

namespace pm::geo {

namespace {
// Rings searched on the grid before a query is handed to the KD-tree.
constexpr int fallback_rings = 1;
}  // namespace

template <class T>
T PointGrid<T>::squared_distance(int index, const Point& q) const {
  // The same arithmetic as the grid search, so both paths report identical values.
  return static_cast<T>((points_.row(index).template cast<double>() - q.template cast<double>()).squaredNorm());
}

template <class T>
struct PointGrid<T>::Fallback {
  explicit Fallback(const Points& points) : tree(points) {}
  KdTreeT<T> tree;
};

template <class T>
PointGrid<T>::PointGrid() = default;
template <class T>
PointGrid<T>::PointGrid(const Points& points, double cell) {
  build(points, cell);
}
template <class T>
PointGrid<T>::~PointGrid() = default;
template <class T>
PointGrid<T>::PointGrid(PointGrid&&) noexcept = default;
template <class T>
PointGrid<T>& PointGrid<T>::operator=(PointGrid&&) noexcept = default;

template <class T>
const typename PointGrid<T>::Fallback& PointGrid<T>::fallback() const {
  if (!fallback_) fallback_ = std::make_unique<Fallback>(points_);
  return *fallback_;
}

template <class T>
void PointGrid<T>::build(const Points& points, double cell) {
  const Eigen::Index n = points.rows();
  if (n == 0) throw InputError("point grid: empty point set");
  if (!points.allFinite()) throw InputError("point grid: non-finite coordinates");
  points_ = points;
  fallback_.reset();
  const Point lo = points.colwise().minCoeff(), hi = points.colwise().maxCoeff();
  const Eigen::Vector3d extent = (hi - lo).template cast<double>().transpose();
  if (!(cell > 0)) {
    // Samples on a surface inside the box: spacing ~ sqrt(area / n) with area ~ half the box's
    // surface (a sphere covers 52% of its box's surface); two spacings per cell.
    const double box_area = 2 * (extent.x() * extent.y() + extent.y() * extent.z() + extent.z() * extent.x());
    cell = 2.0 * std::sqrt(std::max(box_area, 1e-300) / (2.0 * static_cast<double>(n)));
  }
  // At most ~4 cells per point (and at least one cell per axis).
  for (;;) {
    const double cells = std::ceil(extent.x() / cell + 1e-9) * std::ceil(extent.y() / cell + 1e-9) *
                         std::ceil(extent.z() / cell + 1e-9);
    if (cells <= 4.0 * static_cast<double>(n) + 64) break;
    cell *= 1.25;
  }
  h_ = cell;
  origin_ = lo;
  nx_ = std::max(1, static_cast<int>(std::ceil(extent.x() / h_ + 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil(extent.y() / h_ + 1e-9)));
  nz_ = std::max(1, static_cast<int>(std::ceil(extent.z() / h_ + 1e-9)));
  const std::size_t cells = static_cast<std::size_t>(nx_) * ny_ * nz_;
  start_.assign(cells + 1, 0);
  std::vector<int> cell_id(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    int cx, cy, cz;
    cell_id[i] = static_cast<int>(cell_of(points.row(i), cx, cy, cz));
    ++start_[static_cast<std::size_t>(cell_id[i]) + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  order_.resize(static_cast<std::size_t>(n));
  sorted_.resize(n, 3);
  std::vector<int> cursor(start_.begin(), start_.end() - 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int at = cursor[static_cast<std::size_t>(cell_id[i])]++;
    order_[static_cast<std::size_t>(at)] = static_cast<int>(i);
    sorted_.row(at) = points.row(i);
  }
}

template <class T>
long PointGrid<T>::cell_of(const Point& q, int& cx, int& cy, int& cz) const {
  auto axis = [&](T v, T o, int n) {
    const long c = static_cast<long>(std::floor((static_cast<double>(v) - static_cast<double>(o)) / h_));
    return static_cast<int>(std::clamp<long>(c, 0, n - 1));
  };
  cx = axis(q.x(), origin_.x(), nx_);
  cy = axis(q.y(), origin_.y(), ny_);
  cz = axis(q.z(), origin_.z(), nz_);
  return (static_cast<long>(cz) * ny_ + cy) * nx_ + cx;
}

template <class T>
typename PointGrid<T>::Hit PointGrid<T>::nearest(const Point& q) const {
  Hit hit = nearest_within_rings(q, fallback_rings);
  if (hit.index >= 0) return hit;
  const int index = fallback().tree.nearest(q).index;
  return {index, squared_distance(index, q)};
}

template <class T>
typename PointGrid<T>::Hit PointGrid<T>::nearest_within_rings(const Point& q, int max_ring_limit) const {
  PELVIMESH_ASSERT(!order_.empty());
  int cx, cy, cz;
  cell_of(q, cx, cy, cz);
  // Offsets of q inside the grid, in cell units (may lie outside [0, n] for outside queries).
  const double fx = (static_cast<double>(q.x()) - static_cast<double>(origin_.x())) / h_;
  const double fy = (static_cast<double>(q.y()) - static_cast<double>(origin_.y())) / h_;
  const double fz = (static_cast<double>(q.z()) - static_cast<double>(origin_.z())) / h_;
  double best = std::numeric_limits<double>::infinity();
  int best_sorted = -1;
  // Squared distance (in cell units) from q to the box of cells [c, c+1) along one axis.
  auto gap = [](double f, int c) {
    const double d = f < c ? c - f : (f > c + 1 ? f - (c + 1) : 0.0);
    return d * d;
  };
  auto scan_cell = [&](int x, int y, int z) {
    const long c = (static_cast<long>(z) * ny_ + y) * nx_ + x;
    for (int s = start_[static_cast<std::size_t>(c)]; s < start_[static_cast<std::size_t>(c) + 1]; ++s) {
      const double d = (sorted_.row(s).template cast<double>() - q.template cast<double>()).squaredNorm();
      if (d < best || (d == best && best_sorted >= 0 &&
                       order_[static_cast<std::size_t>(s)] < order_[static_cast<std::size_t>(best_sorted)])) {
        best = d;
        best_sorted = s;
      }
    }
  };
  const double h2 = h_ * h_;
  // Grow Chebyshev rings around q's cell; in each ring visit only cells whose box can still hold
  // a closer point; stop when the whole next ring is farther than the best distance.
  const int max_ring = max_ring_limit < 0 ? std::max({nx_, ny_, nz_}) : max_ring_limit;
  bool resolved = false;
  for (int r = 0; r <= max_ring; ++r) {
    for (int z = cz - r; z <= cz + r; ++z) {
      if (z < 0 || z >= nz_) continue;
      const double gz = gap(fz, z);
      for (int y = cy - r; y <= cy + r; ++y) {
        if (y < 0 || y >= ny_) continue;
        const double gy = gap(fy, y) + gz;
        const bool on_shell_yz = std::abs(z - cz) == r || std::abs(y - cy) == r;
        for (int x = cx - r; x <= cx + r; x += (on_shell_yz || r == 0) ? 1 : 2 * r) {
          if (x < 0 || x >= nx_) continue;
          if ((gap(fx, x) + gy) * h2 > best) continue;
          scan_cell(x, y, z);
        }
      }
    }
    // Every cell not yet visited lies beyond one of the block's open sides (a side that has not
    // reached the grid's edge); q is at least `out` cells from all of them. Ties beyond the block
    // must still be visited, hence the strict comparison.
    double out = std::numeric_limits<double>::infinity();
    if (cx - r > 0) out = std::min(out, fx - (cx - r));
    if (cx + r < nx_ - 1) out = std::min(out, (cx + r + 1) - fx);
    if (cy - r > 0) out = std::min(out, fy - (cy - r));
    if (cy + r < ny_ - 1) out = std::min(out, (cy + r + 1) - fy);
    if (cz - r > 0) out = std::min(out, fz - (cz - r));
    if (cz + r < nz_ - 1) out = std::min(out, (cz + r + 1) - fz);
    if (out == std::numeric_limits<double>::infinity() || (best_sorted >= 0 && out > 0 && out * out * h2 > best)) {
      resolved = true;  // the block covers the grid, or nothing outside it can be closer
      break;
    }
  }
  if (!resolved) return {-1, 0};
  PELVIMESH_ASSERT(best_sorted >= 0);
  return {order_[static_cast<std::size_t>(best_sorted)], static_cast<T>(best)};
}

template <class T>
void PointGrid<T>::nearest_all(const Points& queries, std::vector<int>& index, std::vector<T>& squared) const {
  index.resize(static_cast<std::size_t>(queries.rows()));
  squared.resize(static_cast<std::size_t>(queries.rows()));
  std::atomic<bool> far{false};
  pm::parallel_for(queries.rows(), 512, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t i = b; i < e; ++i) {
      const Hit h = nearest_within_rings(queries.row(i), fallback_rings);
      index[static_cast<std::size_t>(i)] = h.index;
      squared[static_cast<std::size_t>(i)] = h.squared;
      if (h.index < 0) far = true;
    }
  });
  if (!far) return;
  const auto& tree = fallback().tree;  // built once, serially, before the parallel pass
  pm::parallel_for(queries.rows(), 512, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t i = b; i < e; ++i)
      if (index[static_cast<std::size_t>(i)] < 0) {
        const int n = tree.nearest(queries.row(i)).index;
        index[static_cast<std::size_t>(i)] = n;
        squared[static_cast<std::size_t>(i)] = squared_distance(n, queries.row(i));
      }
  });
}

template class PointGrid<float>;
template class PointGrid<double>;

}  // namespace pm::geo
