// Last crossings of rays from one point: see ray_cast.h.
#include "geometry/ray_cast.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {

namespace {

// Triangles filed by grid cell (x fastest), compressed: cell c holds ids[start[c] .. start[c + 1]).
struct TriangleGrid {
  Eigen::Vector3d min;
  double cell = 1.0;
  std::array<int, 3> n{1, 1, 1};
  std::vector<int> start, ids;

  int axis_cell(double x, int a) const {
    const double c = std::floor((x - min[a]) / cell);
    return static_cast<int>(std::clamp(c, 0.0, static_cast<double>(n[a] - 1)));
  }
  int index(int i, int j, int k) const { return (k * n[1] + j) * n[0] + i; }
};

TriangleGrid file_triangles(const Mesh& m) {
  TriangleGrid g;
  Eigen::Vector3d lo = m.V.colwise().minCoeff().transpose(), hi = m.V.colwise().maxCoeff().transpose();
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-9);
  // As many cells in the box as triangles (at most 128 along an axis): a ray passes ~cbrt(F)
  // cells and a surface cell holds a few triangles.
  const double volume = extent.prod();
  g.cell = std::cbrt(volume / std::max<double>(1.0, static_cast<double>(m.F.rows())));
  g.cell = std::max(g.cell, extent.maxCoeff() / 128.0);
  for (int a = 0; a < 3; ++a) g.n[a] = std::max(1, static_cast<int>(std::ceil(extent[a] / g.cell)));
  g.min = lo;
  const std::size_t cells = static_cast<std::size_t>(g.n[0]) * g.n[1] * g.n[2];
  g.start.assign(cells + 1, 0);
  auto range = [&](Eigen::Index f, std::array<int, 3>& c0, std::array<int, 3>& c1) {
    for (int a = 0; a < 3; ++a) {
      double t_lo = m.V(m.F(f, 0), a), t_hi = t_lo;
      for (int k = 1; k < 3; ++k) t_lo = std::min(t_lo, m.V(m.F(f, k), a)), t_hi = std::max(t_hi, m.V(m.F(f, k), a));
      c0[a] = g.axis_cell(t_lo, a);
      c1[a] = g.axis_cell(t_hi, a);
    }
  };
  std::array<int, 3> c0, c1;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> fill;
    if (pass == 1) {
      for (std::size_t c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
      g.ids.resize(static_cast<std::size_t>(g.start[cells]));
      fill.assign(g.start.begin(), g.start.end() - 1);
    }
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      range(f, c0, c1);
      for (int k = c0[2]; k <= c1[2]; ++k)
        for (int j = c0[1]; j <= c1[1]; ++j)
          for (int i = c0[0]; i <= c1[0]; ++i) {
            const int c = g.index(i, j, k);
            if (pass == 0) ++g.start[static_cast<std::size_t>(c) + 1];
            else g.ids[static_cast<std::size_t>(fill[static_cast<std::size_t>(c)]++)] = static_cast<int>(f);
          }
    }
  }
  return g;
}

// Moller-Trumbore: the ray parameter of the crossing with triangle f, or -1.
double crossing(const Mesh& m, Eigen::Index f, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (det == 0.0) return -1.0;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) / det;
  if (u < 0.0 || u > 1.0) return -1.0;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0.0 || u + v > 1.0) return -1.0;
  const double t = e2.dot(q) / det;
  return t > 0.0 ? t : -1.0;
}

// The ray's parameter range inside the grid's box [t0, t1], or false when it misses the box.
bool clip_to_box(const TriangleGrid& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t0, double& t1) {
  t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double lo = g.min[a], hi = g.min[a] + g.n[a] * g.cell;
    if (d[a] == 0.0) {
      if (o[a] < lo || o[a] > hi) return false;
      continue;
    }
    double ta = (lo - o[a]) / d[a], tb = (hi - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

double last_crossing(const Mesh& m, const TriangleGrid& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     std::vector<int>& stamp, int ray) {
  double t0, t1;
  if (!clip_to_box(g, o, d, t0, t1)) return -1.0;
  const Eigen::Vector3d p = o + t0 * d;
  std::array<int, 3> c, step;
  std::array<double, 3> next, delta;
  for (int a = 0; a < 3; ++a) {
    c[a] = g.axis_cell(p[a], a);
    step[a] = d[a] > 0 ? 1 : (d[a] < 0 ? -1 : 0);
    const double boundary = g.min[a] + (c[a] + (step[a] > 0 ? 1 : 0)) * g.cell;
    next[a] = step[a] == 0 ? std::numeric_limits<double>::infinity() : (boundary - o[a]) / d[a];
    delta[a] = step[a] == 0 ? std::numeric_limits<double>::infinity() : g.cell / std::abs(d[a]);
  }
  double best = -1.0;
  for (;;) {
    const int cell = g.index(c[0], c[1], c[2]);
    for (int k = g.start[static_cast<std::size_t>(cell)]; k < g.start[static_cast<std::size_t>(cell) + 1]; ++k) {
      const int f = g.ids[static_cast<std::size_t>(k)];
      if (stamp[static_cast<std::size_t>(f)] == ray) continue;
      stamp[static_cast<std::size_t>(f)] = ray;
      best = std::max(best, crossing(m, f, o, d));
    }
    const int a = next[0] <= next[1] ? (next[0] <= next[2] ? 0 : 2) : (next[1] <= next[2] ? 1 : 2);
    if (next[a] > t1) break;
    c[a] += step[a];
    if (c[a] < 0 || c[a] >= g.n[a]) break;
    next[a] += delta[a];
  }
  return best;
}

}  // namespace

std::vector<double> last_crossings(const Mesh& surface, const Eigen::Vector3d& origin, const MatX3d& directions) {
  if (surface.F.rows() == 0 || surface.V.rows() == 0) throw InputError("last_crossings: the surface has no triangle");
  if (!origin.allFinite()) throw InputError("last_crossings: the origin is not finite");
  std::vector<Eigen::Vector3d> unit(static_cast<std::size_t>(directions.rows()));
  for (Eigen::Index r = 0; r < directions.rows(); ++r) {
    const Eigen::Vector3d d = directions.row(r).transpose();
    const double length = d.norm();
    if (!(length > 0.0) || !std::isfinite(length))
      throw InputError("last_crossings: direction " + std::to_string(r) + " is zero or not finite");
    unit[static_cast<std::size_t>(r)] = d / length;
  }
  const TriangleGrid grid = file_triangles(surface);
  std::vector<double> out(unit.size(), -1.0);
  pm::parallel_for(static_cast<std::ptrdiff_t>(unit.size()), 128, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    std::vector<int> stamp(static_cast<std::size_t>(surface.F.rows()), -1);
    for (std::ptrdiff_t r = begin; r < end; ++r)
      out[static_cast<std::size_t>(r)] = last_crossing(surface, grid, origin, unit[static_cast<std::size_t>(r)], stamp, static_cast<int>(r));
  });
  return out;
}

}  // namespace pm::geo
