#include "geometry/surface_distance.h"

#include <algorithm>
#include <limits>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {

// Voronoi regions of the triangle (Ericson, Real-Time Collision Detection, 5.1.5), rewritten.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) {
    // Degenerate (collinear) triangle: the closest of its three edges.
    auto on_segment = [&](const Eigen::Vector3d& s, const Eigen::Vector3d& t) {
      const Eigen::Vector3d d = t - s;
      const double len2 = d.squaredNorm();
      const double u = len2 > 0 ? std::clamp((p - s).dot(d) / len2, 0.0, 1.0) : 0.0;
      return Eigen::Vector3d(s + u * d);
    };
    Eigen::Vector3d best = on_segment(a, b);
    for (const Eigen::Vector3d& cand : {on_segment(b, c), on_segment(c, a)})
      if ((cand - p).squaredNorm() < (best - p).squaredNorm()) best = cand;
    return best;
  }
  const double v = vb / denom, w = vc / denom;
  return a + ab * v + ac * w;
}

SurfaceDistance::SurfaceDistance(const MatX3d& V, const MatX3i& F) : V_(V), F_(F) {
  if (F.rows() == 0) throw InputError("surface distance: the mesh has no faces");
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()) throw InputError("surface distance: face index out of range");
  order_.resize(static_cast<std::size_t>(F.rows()));
  centroid_.resize(order_.size());
  for (int f = 0; f < F.rows(); ++f) {
    order_[static_cast<std::size_t>(f)] = f;
    centroid_[static_cast<std::size_t>(f)] =
        (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))).transpose() / 3.0;
  }
  nodes_.reserve(2 * order_.size() / 4 + 8);
  build(0, static_cast<int>(F.rows()));
}

int SurfaceDistance::build(int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int k = begin; k < end; ++k)
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d v = V_.row(F_(order_[static_cast<std::size_t>(k)], c)).transpose();
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  nodes_[static_cast<std::size_t>(id)].lo = lo;
  nodes_[static_cast<std::size_t>(id)].hi = hi;
  if (end - begin <= 4) {
    nodes_[static_cast<std::size_t>(id)].begin = begin;
    nodes_[static_cast<std::size_t>(id)].end = end;
    return id;
  }
  int axis;
  (hi - lo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int x, int y) {
    const double cx = centroid_[static_cast<std::size_t>(x)][axis], cy = centroid_[static_cast<std::size_t>(y)][axis];
    return cx < cy || (cx == cy && x < y);
  });
  const int left = build(begin, mid);
  const int right = build(mid, end);
  nodes_[static_cast<std::size_t>(id)].left = left;
  nodes_[static_cast<std::size_t>(id)].right = right;
  return id;
}

ClosestPoint SurfaceDistance::closest(const Eigen::Vector3d& q) const {
  auto box_distance = [&](const Node& n) {
    const Eigen::Vector3d d = (n.lo - q).cwiseMax(q - n.hi).cwiseMax(0.0);
    return d.squaredNorm();
  };
  ClosestPoint best;
  best.squared = std::numeric_limits<double>::infinity();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[static_cast<std::size_t>(stack[--top])];
    if (box_distance(n) > best.squared) continue;
    if (n.left < 0) {
      for (int k = n.begin; k < n.end; ++k) {
        const int f = order_[static_cast<std::size_t>(k)];
        const Eigen::Vector3d p = closest_point_on_triangle(q, V_.row(F_(f, 0)).transpose(),
                                                            V_.row(F_(f, 1)).transpose(), V_.row(F_(f, 2)).transpose());
        const double d = (p - q).squaredNorm();
        if (d < best.squared || (d == best.squared && f < best.face)) best = {p, f, d};
      }
      continue;
    }
    // Visit the nearer child first (pushed last).
    const Node& l = nodes_[static_cast<std::size_t>(n.left)];
    const Node& r = nodes_[static_cast<std::size_t>(n.right)];
    const bool left_first = box_distance(l) <= box_distance(r);
    PELVIMESH_ASSERT(top + 2 <= 128);
    stack[top++] = left_first ? n.right : n.left;
    stack[top++] = left_first ? n.left : n.right;
  }
  return best;
}

Eigen::VectorXd SurfaceDistance::distances(const MatX3d& queries) const {
  Eigen::VectorXd d(queries.rows());
  pm::parallel_for(queries.rows(), 256, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t i = b; i < e; ++i) d[i] = std::sqrt(closest(queries.row(i).transpose()).squared);
  });
  return d;
}

}  // namespace pm::geo
