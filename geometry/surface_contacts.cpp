#include "geometry/surface_contacts.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "geometry/inside.h"
#include "geometry/mesh_measures.h"
#include "geometry/self_intersection.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

bool boxes_overlap(const BoundingBox& a, const BoundingBox& b) {
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

BoundingBox intersection(const BoundingBox& a, const BoundingBox& b) {
  return {a.min.cwiseMax(b.min), a.max.cwiseMin(b.max)};
}

// Faces of m whose bounding box meets `box`.
std::vector<int> faces_in(const Mesh& m, const BoundingBox& box) {
  std::vector<int> out;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    BoundingBox fb{m.V.row(m.F(f, 0)).transpose(), m.V.row(m.F(f, 0)).transpose()};
    for (int c = 1; c < 3; ++c) {
      fb.min = fb.min.cwiseMin(m.V.row(m.F(f, c)).transpose());
      fb.max = fb.max.cwiseMax(m.V.row(m.F(f, c)).transpose());
    }
    if (boxes_overlap(fb, box)) out.push_back(static_cast<int>(f));
  }
  return out;
}

void check_faces(const Mesh& m) {
  if (m.F.size() > 0 && (m.F.minCoeff() < 0 || m.F.maxCoeff() >= m.V.rows()))
    throw InputError("surface contacts: face index out of range");
}

// Vertices of `m` (inside `box`) that lie inside the closed surface `other`.
std::vector<int> vertices_inside(const Mesh& m, const Mesh& other, const BoundingBox& box) {
  std::vector<int> candidates;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v)
    if ((m.V.row(v).transpose().array() >= box.min.array()).all() && (m.V.row(v).transpose().array() <= box.max.array()).all())
      candidates.push_back(static_cast<int>(v));
  if (candidates.empty()) return {};
  MatX3d Q(static_cast<Eigen::Index>(candidates.size()), 3);
  for (std::size_t i = 0; i < candidates.size(); ++i) Q.row(static_cast<Eigen::Index>(i)) = m.V.row(candidates[i]);
  const Eigen::VectorXd w = winding_number(other.V, other.F, Q);
  std::vector<int> out;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (w[static_cast<Eigen::Index>(i)] > 0.5) out.push_back(candidates[i]);
  return out;
}

// Moves `moving` vertices of m inwards by `step` along their normals, then one Laplacian step
// (halfway to the ring's mean) on them. Returns the moved mesh.
Mesh retract(const Mesh& m, const std::vector<int>& moving, double step, const std::vector<std::vector<int>>& ring) {
  Mesh out = m;
  const MatX3d n = vertex_normals(m);
  for (int v : moving) out.V.row(v) -= step * n.row(v);
  const MatX3d moved = out.V;
  for (int v : moving) {
    Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
    for (int u : ring[static_cast<std::size_t>(v)]) mean += moved.row(u);
    if (!ring[static_cast<std::size_t>(v)].empty()) mean /= static_cast<double>(ring[static_cast<std::size_t>(v)].size());
    out.V.row(v) = 0.5 * (moved.row(v) + mean);
  }
  return out;
}

// The vertices to move on side 0 (a) or 1 (b): those of crossing faces and those inside the other.
std::vector<int> moving_vertices(const Mesh& m, const Mesh& other, const SurfaceContact& c, int side, const BoundingBox& box) {
  std::vector<int> out = vertices_inside(m, other, box);
  for (const auto& pair : c.crossing)
    for (int k = 0; k < 3; ++k) out.push_back(m.F(pair[static_cast<std::size_t>(side)], k));
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

SurfaceContact surface_contact(const Mesh& a, const Mesh& b) {
  check_faces(a);
  check_faces(b);
  SurfaceContact out;
  if (a.F.rows() == 0 || b.F.rows() == 0) return out;
  const BoundingBox ba = bounding_box(a), bb = bounding_box(b);
  if (!boxes_overlap(ba, bb)) return out;
  const BoundingBox box = intersection(ba, bb);
  const std::vector<int> fa = faces_in(a, box), fb = faces_in(b, box);
  if (!fa.empty() && !fb.empty()) {
    Mesh both;
    both.V.resize(a.V.rows() + b.V.rows(), 3);
    both.V << a.V, b.V;
    both.F.resize(static_cast<Eigen::Index>(fa.size() + fb.size()), 3);
    for (std::size_t i = 0; i < fa.size(); ++i) both.F.row(static_cast<Eigen::Index>(i)) = a.F.row(fa[i]);
    for (std::size_t i = 0; i < fb.size(); ++i)
      both.F.row(static_cast<Eigen::Index>(fa.size() + i)) = b.F.row(fb[i]).array() + static_cast<int>(a.V.rows());
    const int na = static_cast<int>(fa.size());
    for (const auto& p : self_intersections(both))
      if (p[0] < na && p[1] >= na) out.crossing.push_back({fa[static_cast<std::size_t>(p[0])], fb[static_cast<std::size_t>(p[1] - na)]});
    std::sort(out.crossing.begin(), out.crossing.end());
  }
  if (out.crossing.empty()) {
    const Eigen::VectorXd wa = winding_number(b.V, b.F, a.V.topRows(1));
    const Eigen::VectorXd wb = winding_number(a.V, a.F, b.V.topRows(1));
    out.a_inside_b = wa[0] > 0.5;
    out.b_inside_a = wb[0] > 0.5;
  }
  return out;
}

SeparationResult separate_surfaces(Mesh& a, Mesh& b, const SeparationOptions& options) {
  SeparationResult result;
  SurfaceContact c = surface_contact(a, b);
  result.crossing_before = static_cast<int>(c.crossing.size());
  if (c.crossing.empty()) return result;
  const auto ring_a = vertex_neighbors(a.F, static_cast<int>(a.V.rows()));
  const auto ring_b = vertex_neighbors(b.F, static_cast<int>(b.V.rows()));
  const MatX3d a0 = a.V, b0 = b.V;
  double step = options.step_mm;
  for (int round = 1; round <= options.max_rounds && !c.crossing.empty(); ++round) {
    result.rounds = round;
    const BoundingBox box = intersection(bounding_box(a), bounding_box(b));
    const std::vector<int> ma = moving_vertices(a, b, c, 0, box), mb = moving_vertices(b, a, c, 1, box);
    bool moved = false;
    for (double s = step; s >= options.step_mm / 16 && !moved; s *= 0.5) {
      Mesh ta = retract(a, ma, s, ring_a), tb = retract(b, mb, s, ring_b);
      if (!self_intersections(ta).empty() || !self_intersections(tb).empty()) continue;
      a = std::move(ta);
      b = std::move(tb);
      moved = true;
    }
    if (!moved) break;
    step += 0.5 * options.step_mm;
    c = surface_contact(a, b);
  }
  result.crossing_after = static_cast<int>(c.crossing.size());
  for (Eigen::Index v = 0; v < a.V.rows(); ++v) {
    const double d = (a.V.row(v) - a0.row(v)).norm();
    if (d > 0) ++result.moved_vertices;
    result.max_move_mm = std::max(result.max_move_mm, d);
  }
  for (Eigen::Index v = 0; v < b.V.rows(); ++v) {
    const double d = (b.V.row(v) - b0.row(v)).norm();
    if (d > 0) ++result.moved_vertices;
    result.max_move_mm = std::max(result.max_move_mm, d);
  }
  return result;
}

}  // namespace pm::geo
