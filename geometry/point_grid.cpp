#include "geometry/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/nearest_scan.h"

namespace pm::geo {

namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();
// Cell edge in mean sample spacings. Measured for nearest_all (3 query sets of 5000 against 5000
// ellipsoid samples, as one objective step, one thread, interleaved runs): near the surface
// 2.5 -> 0.80 ms, 3 -> 0.89, 4 -> 0.97; a cold start (template 1.4 x the target) 2.5 -> 9.5 ms,
// 3 -> 8.0, 4 -> 6.3. Fewer, fuller cells fill more SIMD lanes per cell and bound far queries
// sooner; smaller ones hold fewer points per block.
constexpr double spacings_per_cell = 3.0;
constexpr double max_cells_per_point = 8.0;
// Pruning bounds are compared with this much slack, so a point the cell arithmetic places a
// rounding error outside its box is still visited (ties included): cost nil, exactness kept.
constexpr double relative_slack = 1e-9, absolute_slack = 1e-12;
// Squared distance (cell units) from coordinate f to the slab [c, c+1] of cell c along one axis.
double gap2(double f, int c) {
  const double d = f < c ? c - f : (f > c + 1 ? f - (c + 1) : 0.0);
  return d * d;
}

// The cell of coordinate f (cell units) on an axis of n cells; far-away values clamp to the ends.
int clamp_cell(double f, int n) { return static_cast<int>(std::clamp(std::floor(f), 0.0, static_cast<double>(n - 1))); }

}  // namespace

template <class T>
void PointGrid<T>::build(PointsRef points, double cell) {
  const Eigen::Index n = points.rows();
  if (n == 0) throw InputError("point grid: empty point set");
  if (n > std::numeric_limits<int>::max() / 2) throw InputError("point grid: too many points");
  if (!points.allFinite()) throw InputError("point grid: non-finite coordinates");
  double lo[3], extent[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = static_cast<double>(points.col(k).minCoeff());
    extent[k] = static_cast<double>(points.col(k).maxCoeff()) - lo[k];
  }
  if (!(cell > 0)) {
    // Samples on a surface inside the box: spacing ~ sqrt(area / n) with area ~ half the box's
    // surface (a sphere covers 52% of its box's surface).
    const double box_area = 2 * (extent[0] * extent[1] + extent[1] * extent[2] + extent[2] * extent[0]);
    cell = spacings_per_cell * std::sqrt(box_area / (2.0 * static_cast<double>(n)));
    if (!(cell > 0) || !std::isfinite(cell)) cell = std::max({extent[0], extent[1], extent[2], 1.0});
  }
  auto cells_along = [&](int k, double h) { return std::max(1.0, std::ceil(extent[k] / h)); };
  while (cells_along(0, cell) * cells_along(1, cell) * cells_along(2, cell) >
         max_cells_per_point * static_cast<double>(n) + 64)
    cell *= 1.25;
  h_ = cell;
  inv_h_ = 1.0 / cell;
  for (int k = 0; k < 3; ++k) {
    origin_[k] = lo[k];
    n_[k] = static_cast<int>(cells_along(k, h_));
  }
  const std::size_t cells = static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1]) * static_cast<std::size_t>(n_[2]);
  // Counting sort by cell: stable, so equal cells keep increasing original rows.
  start_.assign(cells + 1, 0);
  std::vector<int> cell_id(static_cast<std::size_t>(n));
  pm::parallel_for(n, 2048, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t i = b; i < e; ++i) {
      int c[3];
      for (int k = 0; k < 3; ++k) c[k] = clamp_cell((static_cast<double>(points(i, k)) - origin_[k]) * inv_h_, n_[k]);
      cell_id[static_cast<std::size_t>(i)] = (c[2] * n_[1] + c[1]) * n_[0] + c[0];
    }
  });
  for (const int id : cell_id) ++start_[static_cast<std::size_t>(id) + 1];
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  order_.resize(static_cast<std::size_t>(n));
  xyz_.resize(3 * static_cast<std::size_t>(n));
  std::vector<int> cursor(start_.begin(), start_.end() - 1);
  // Padding past the last point: far away, so a lane that reads it never wins the filter.
  const std::size_t padded = static_cast<std::size_t>(n) + static_cast<std::size_t>(detail::Lanes<T>::count);
  const T far = std::numeric_limits<T>::max();
  x_.assign(padded, far);
  y_.assign(padded, far);
  z_.assign(padded, far);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::size_t at = static_cast<std::size_t>(cursor[static_cast<std::size_t>(cell_id[static_cast<std::size_t>(i)])]++);
    order_[at] = static_cast<int>(i);
    for (int k = 0; k < 3; ++k) xyz_[3 * at + static_cast<std::size_t>(k)] = points(i, k);
    x_[at] = points(i, 0), y_[at] = points(i, 1), z_[at] = points(i, 2);
  }
}

template <class T>
typename PointGrid<T>::Hit PointGrid<T>::search(const T* query) const {
  PELVIMESH_ASSERT(!order_.empty());
  const double q[3] = {static_cast<double>(query[0]), static_cast<double>(query[1]), static_cast<double>(query[2])};
  double best = infinity;
  int best_index = std::numeric_limits<int>::max();
  if (!search_block(q, best, best_index)) search_rings(q, best, best_index);
  PELVIMESH_ASSERT(best < infinity);
  return {best_index, static_cast<T>(best)};
}

template <class T>
bool PointGrid<T>::search_block(const double* q, double& best, int& best_index) const {
  // Per axis: the two cells nearest to the query (one on a one-cell axis), and how far the query
  // lies inside the block's faces (infinite at the grid's ends: no point lies beyond them).
  int lo[3], hi[3];
  double margin = infinity;
  for (int k = 0; k < 3; ++k) {
    const double f = (q[k] - origin_[k]) * inv_h_;
    if (!(f >= 0.0 && f <= n_[k])) return false;  // outside the box: the ring search handles it
    const int c = clamp_cell(f, n_[k]);
    lo[k] = std::max(0, f - c < 0.5 ? c - 1 : c);
    hi[k] = std::min(n_[k] - 1, lo[k] + 1);
    if (lo[k] > 0) margin = std::min(margin, f - lo[k]);
    if (hi[k] < n_[k] - 1) margin = std::min(margin, hi[k] + 1 - f);
  }
  // The runs of the block: one per (y, z) row, x from lo[0] to hi[0].
  int run_begin[4], run_end[4], runs = 0;
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const std::size_t row = (static_cast<std::size_t>(z) * static_cast<std::size_t>(n_[1]) + static_cast<std::size_t>(y)) *
                              static_cast<std::size_t>(n_[0]);
      run_begin[runs] = start_[row + static_cast<std::size_t>(lo[0])];
      run_end[runs] = start_[row + static_cast<std::size_t>(hi[0]) + 1];
      ++runs;
    }
  const Eigen::RowVector3d qv(q[0], q[1], q[2]);
  auto exact = [&](int s) {
    // Written as the callers' reference loops write it, so the rounding is the same.
    const double e = (Eigen::Map<const Point>(xyz_.data() + 3 * static_cast<std::size_t>(s)).template cast<double>() - qv).squaredNorm();
    const int index = order_[static_cast<std::size_t>(s)];
    if (e < best || (e == best && index < best_index)) best = e, best_index = index;
  };
  if (!detail::scan_nearest(x_.data(), y_.data(), z_.data(), size(), run_begin, run_end, runs, q, exact)) return false;
  // Final when no point outside the block can be as close (slack as in the ring search).
  return best * (1 + relative_slack) + absolute_slack < margin * margin * h_ * h_;
}

template <class T>
void PointGrid<T>::search_rings(const double* q, double& best, int& best_index) const {
  double f[3];  // the query in cell units (outside [0, n] for queries outside the box)
  int c[3];
  for (int k = 0; k < 3; ++k) {
    f[k] = (q[k] - origin_[k]) * inv_h_;
    c[k] = clamp_cell(f[k], n_[k]);
  }
  const int nx = n_[0], ny = n_[1], nz = n_[2];
  const double inv_h2 = inv_h_ * inv_h_;
  // The largest squared gap (cell units) a cell may have and still hold a point as close as `best`.
  auto limit = [&] { return best * inv_h2 * (1 + relative_slack) + absolute_slack; };
  const Eigen::RowVector3d qv(q[0], q[1], q[2]);
  // Two passes per block of a run: the distances and their minimum (no dependency on `best`, so
  // the loop pipelines), then, only if the block can win, the lowest original row at that minimum.
  auto scan = [&](int s0, int s1) {
    constexpr int block = 32;
    double d[block];
    for (int b = s0; b < s1; b += block) {
      const int e = std::min(s1, b + block);
      double m = infinity;
      for (int s = b; s < e; ++s) {
        // Written as the callers' reference loops write it, so the rounding is the same.
        d[s - b] =
            (Eigen::Map<const Point>(xyz_.data() + 3 * static_cast<std::size_t>(s)).template cast<double>() - qv).squaredNorm();
        m = std::min(m, d[s - b]);
      }
      if (m > best) continue;
      for (int s = b; s < e; ++s)
        if (d[s - b] == m) {
          const int index = order_[static_cast<std::size_t>(s)];
          if (m < best || index < best_index) best = m, best_index = index;
        }
    }
  };
  // Range of cells along an axis whose slab is within sqrt(room) of f (room in cell units^2).
  auto span = [](double f, double room, int n, int& a, int& b) {
    const double rad = std::sqrt(room) * (1 + relative_slack);
    a = static_cast<int>(std::clamp(std::ceil(f - rad - 1), 0.0, static_cast<double>(n)));
    b = static_cast<int>(std::clamp(std::floor(f + rad), -1.0, static_cast<double>(n - 1)));
  };
  // One grid row (y, z) with squared yz-gap g: the x-span that can still beat `best`, as one run.
  auto scan_row = [&](int y, int z, double g, bool skip_own) {
    const std::size_t row = (static_cast<std::size_t>(z) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(y)) *
                            static_cast<std::size_t>(nx);
    int x0 = 0, x1 = nx - 1;
    if (best < infinity) {
      const double room = limit() - g;
      if (room < 0) return;
      span(f[0], room, nx, x0, x1);
    }
    if (!skip_own) {
      if (x0 <= x1) scan(start_[row + static_cast<std::size_t>(x0)], start_[row + static_cast<std::size_t>(x1) + 1]);
      return;
    }
    const std::size_t own = row + static_cast<std::size_t>(c[0]);
    if (x0 < c[0]) scan(start_[row + static_cast<std::size_t>(x0)], start_[own]);
    if (x1 > c[0]) scan(start_[own + 1], start_[row + static_cast<std::size_t>(x1) + 1]);
  };

  // The query's own cell first: usually it bounds the search to a few neighbouring runs.
  const std::size_t own_cell =
      (static_cast<std::size_t>(c[2]) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(c[1])) *
          static_cast<std::size_t>(nx) +
      static_cast<std::size_t>(c[0]);
  scan(start_[own_cell], start_[own_cell + 1]);
  scan_row(c[1], c[2], gap2(f[1], c[1]) + gap2(f[2], c[2]), true);
  // Chebyshev rings of rows around (c[1], c[2]); every row of ring r has been scanned (over the
  // x-span that matters) before the bound for the rows outside the ring is tested.
  for (int r = 1;; ++r) {
    // Rows outside the block [c-r+1, c+r-1]^2 lie at least `out` cells away in y or z.
    double out = infinity;
    if (c[1] - r + 1 > 0) out = std::min(out, f[1] - (c[1] - r + 1));
    if (c[1] + r - 1 < ny - 1) out = std::min(out, (c[1] + r) - f[1]);
    if (c[2] - r + 1 > 0) out = std::min(out, f[2] - (c[2] - r + 1));
    if (c[2] + r - 1 < nz - 1) out = std::min(out, (c[2] + r) - f[2]);
    if (out == infinity || (best < infinity && out * out > limit())) break;
    for (int z : {c[2] - r, c[2] + r}) {  // the two full yz-rows of the ring
      if (z < 0 || z >= nz) continue;
      const double gz = gap2(f[2], z);
      int y0 = std::max(0, c[1] - r), y1 = std::min(ny - 1, c[1] + r);
      if (best < infinity) {
        if (gz > limit()) continue;
        int a, b;
        span(f[1], limit() - gz, ny, a, b);
        y0 = std::max(y0, a), y1 = std::min(y1, b);
      }
      for (int y = y0; y <= y1; ++y) {
        const double g = gz + gap2(f[1], y);
        if (best == infinity || g <= limit()) scan_row(y, z, g, false);
      }
    }
    for (int y : {c[1] - r, c[1] + r}) {  // the two side columns, without their corners
      if (y < 0 || y >= ny) continue;
      const double gy = gap2(f[1], y);
      int z0 = std::max(0, c[2] - r + 1), z1 = std::min(nz - 1, c[2] + r - 1);
      if (best < infinity) {
        if (gy > limit()) continue;
        int a, b;
        span(f[2], limit() - gy, nz, a, b);
        z0 = std::max(z0, a), z1 = std::min(z1, b);
      }
      for (int z = z0; z <= z1; ++z) {
        const double g = gy + gap2(f[2], z);
        if (best == infinity || g <= limit()) scan_row(y, z, g, false);
      }
    }
  }
}

template <class T>
typename PointGrid<T>::Hit PointGrid<T>::nearest(const Point& q) const {
  if (!q.allFinite()) throw InputError("point grid: non-finite query");
  return search(q.data());
}

template <class T>
void PointGrid<T>::search_group(PointsRef queries, const int* rows, int count, int cell, std::vector<int>& index,
                                std::vector<T>& squared) const {
  using L = detail::Lanes<T>;
  using V = typename L::type;
  using Mask = decltype(V{} < V{});
  constexpr int lanes = L::count;
  PELVIMESH_ASSERT(count >= 1 && count <= lanes);
  const int nx = n_[0], ny = n_[1];
  const int c[3] = {cell % nx, (cell / nx) % ny, cell / (nx * ny)};
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = std::max(0, c[k] - 1), hi[k] = std::min(n_[k] - 1, c[k] + 1);
  V qx, qy, qz;  // lanes past `count` repeat the first query; their results are dropped
  for (int l = 0; l < lanes; ++l) {
    const Eigen::Index r = rows[l < count ? l : 0];
    qx[l] = queries(r, 0), qy[l] = queries(r, 1), qz[l] = queries(r, 2);
  }
  // Per lane: the smallest and second smallest T distance over the block, and where the smallest is.
  V m1 = L::splat(std::numeric_limits<T>::infinity()), m2 = m1;
  Mask at{};
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const std::size_t row = (static_cast<std::size_t>(z) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(y)) *
                              static_cast<std::size_t>(nx);
      const int e = start_[row + static_cast<std::size_t>(hi[0]) + 1];
      for (int s = start_[row + static_cast<std::size_t>(lo[0])]; s < e; ++s) {
        const T* p = xyz_.data() + 3 * static_cast<std::size_t>(s);
        const V dx = qx - p[0], dy = qy - p[1], dz = qz - p[2];
        const V d = dx * dx + dy * dy + dz * dz;
        const Mask better = d < m1;
        m2 = better ? m1 : (d < m2 ? d : m2);
        m1 = better ? d : m1;
        at = better ? Mask{} + s : at;
      }
    }
  for (int l = 0; l < count; ++l) {
    const int r = rows[l];
    const T q[3] = {qx[l], qy[l], qz[l]};
    // Final only when the T minimum is unambiguous (the exact nearest of the block is then that
    // point: any other lies above the filter threshold) and closer than the block's faces.
    const double threshold = static_cast<double>(m1[l]) * (1 + detail::nearest_filter_slack) + std::numeric_limits<T>::min();
    bool final = m1[l] < std::numeric_limits<T>::infinity() && static_cast<double>(m2[l]) > threshold;
    double best = 0;
    int best_index = -1;
    if (final) {
      const int s = static_cast<int>(at[l]);
      const Eigen::RowVector3d qv(q[0], q[1], q[2]);
      best = (Eigen::Map<const Point>(xyz_.data() + 3 * static_cast<std::size_t>(s)).template cast<double>() - qv).squaredNorm();
      best_index = order_[static_cast<std::size_t>(s)];
      double margin = infinity;
      for (int k = 0; k < 3; ++k) {
        const double f = (static_cast<double>(q[k]) - origin_[k]) * inv_h_;
        if (lo[k] > 0) margin = std::min(margin, f - lo[k]);
        if (hi[k] < n_[k] - 1) margin = std::min(margin, hi[k] + 1 - f);
      }
      final = margin > 0 && best * (1 + relative_slack) + absolute_slack < margin * margin * h_ * h_;
    }
    const Hit h = final ? Hit{best_index, static_cast<T>(best)} : search(q);
    index[static_cast<std::size_t>(r)] = h.index;
    squared[static_cast<std::size_t>(r)] = h.squared;
  }
}

template <class T>
void PointGrid<T>::nearest_all(PointsRef queries, std::vector<int>& index, std::vector<T>& squared) const {
  if (!queries.allFinite()) throw InputError("point grid: non-finite query");
  const std::size_t m = static_cast<std::size_t>(queries.rows());
  index.resize(m);
  squared.resize(m);
  // Queries by cell (a counting sort, stable); those outside the box go one by one.
  const std::size_t cells = static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1]) * static_cast<std::size_t>(n_[2]);
  std::vector<int> cell_of(m), first(cells + 1, 0), order(m), outside;
  pm::parallel_for(queries.rows(), 2048, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t i = b; i < e; ++i) {
      int c[3];
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        const double f = (static_cast<double>(queries(i, k)) - origin_[k]) * inv_h_;
        inside = inside && f >= 0.0 && f <= n_[k];
        c[k] = clamp_cell(f, n_[k]);
      }
      cell_of[static_cast<std::size_t>(i)] = inside ? (c[2] * n_[1] + c[1]) * n_[0] + c[0] : -1;
    }
  });
  for (std::size_t i = 0; i < m; ++i) {
    if (cell_of[i] >= 0) ++first[static_cast<std::size_t>(cell_of[i]) + 1];
    else outside.push_back(static_cast<int>(i));
  }
  for (std::size_t c = 0; c < cells; ++c) first[c + 1] += first[c];
  std::vector<int> cursor(first.begin(), first.end() - 1);
  for (std::size_t i = 0; i < m; ++i)
    if (cell_of[i] >= 0) order[static_cast<std::size_t>(cursor[static_cast<std::size_t>(cell_of[i])]++)] = static_cast<int>(i);
  // Groups of up to one lane count of queries from one cell: [begin, end) of `order`.
  constexpr int lanes = detail::Lanes<T>::count;
  struct Group {
    int begin, end, cell;
  };
  std::vector<Group> groups;
  for (std::size_t c = 0; c < cells; ++c)
    for (int g = first[c]; g < first[c + 1]; g += lanes) groups.push_back({g, std::min(g + lanes, first[c + 1]), static_cast<int>(c)});
  pm::parallel_for(static_cast<std::ptrdiff_t>(groups.size()), 32, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t g = b; g < e; ++g) {
      const Group& group = groups[static_cast<std::size_t>(g)];
      search_group(queries, order.data() + group.begin, group.end - group.begin, group.cell, index, squared);
    }
  });
  pm::parallel_for(static_cast<std::ptrdiff_t>(outside.size()), 64, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t k = b; k < e; ++k) {
      const int i = outside[static_cast<std::size_t>(k)];
      const T q[3] = {queries(i, 0), queries(i, 1), queries(i, 2)};
      const Hit h = search(q);
      index[static_cast<std::size_t>(i)] = h.index;
      squared[static_cast<std::size_t>(i)] = h.squared;
    }
  });
}

template class PointGrid<float>;
template class PointGrid<double>;

}  // namespace pm::geo
