#include "geometry/mesh_repair.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <string>

#include "common/error.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

void check_faces(const Mesh& mesh, const char* who) {
  if (mesh.F.size() == 0) return;
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows()) {
    throw InputError(std::string(who) + ": face index outside [0, #V)");
  }
}

// The mesh with the listed faces (ascending) removed.
Mesh without_faces(const Mesh& mesh, const std::vector<int>& drop) {
  Mesh out;
  out.V = mesh.V;
  out.F.resize(mesh.F.rows() - static_cast<Eigen::Index>(drop.size()), 3);
  size_t d = 0;
  Eigen::Index r = 0;
  for (int f = 0; f < mesh.F.rows(); ++f) {
    if (d < drop.size() && drop[d] == f) {
      ++d;
      continue;
    }
    out.F.row(r++) = mesh.F.row(f);
  }
  return out;
}

void flip_face(MatX3i& F, Eigen::Index f) { std::swap(F(f, 1), F(f, 2)); }

}  // namespace

WeldResult weld_vertices(const Mesh& mesh, const WeldOptions& options) {
  check_faces(mesh, "weld_vertices");
  const double tol = options.tolerance;
  if (!(tol > 0.0) || !std::isfinite(tol)) throw InputError("weld_vertices: tolerance must be > 0");
  const Eigen::Index nv = mesh.V.rows();
  using Key = std::array<std::int64_t, 4>;  // cell x, y, z, vertex
  std::vector<Key> keys(static_cast<size_t>(nv));
  for (Eigen::Index v = 0; v < nv; ++v) {
    Key& k = keys[static_cast<size_t>(v)];
    for (int d = 0; d < 3; ++d) {
      const double c = std::floor(mesh.V(v, d) / tol);
      if (!std::isfinite(c) || std::abs(c) > 1e15) {
        throw InputError("weld_vertices: coordinate not finite or too large for the tolerance");
      }
      k[static_cast<size_t>(d)] = static_cast<std::int64_t>(c);
    }
    k[3] = v;
  }
  std::vector<Key> sorted = keys;
  std::sort(sorted.begin(), sorted.end());

  WeldResult out;
  out.old_to_new.assign(static_cast<size_t>(nv), -1);
  std::vector<int> kept;
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (out.old_to_new[static_cast<size_t>(v)] >= 0) continue;
    const int id = static_cast<int>(kept.size());
    kept.push_back(static_cast<int>(v));
    out.old_to_new[static_cast<size_t>(v)] = id;
    const Key& k = keys[static_cast<size_t>(v)];
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const Key lo{k[0] + dx, k[1] + dy, k[2] + dz, -1};
          auto it = std::lower_bound(sorted.begin(), sorted.end(), lo);
          for (; it != sorted.end() && (*it)[0] == lo[0] && (*it)[1] == lo[1] && (*it)[2] == lo[2];
               ++it) {
            const auto w = static_cast<Eigen::Index>((*it)[3]);
            if (w <= v || out.old_to_new[static_cast<size_t>(w)] >= 0) continue;
            if ((mesh.V.row(w) - mesh.V.row(v)).norm() <= tol)
              out.old_to_new[static_cast<size_t>(w)] = id;
          }
        }
  }
  out.mesh.V.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i)
    out.mesh.V.row(static_cast<Eigen::Index>(i)) = mesh.V.row(kept[i]);
  out.mesh.F = mesh.F;
  for (Eigen::Index i = 0; i < out.mesh.F.size(); ++i) {
    out.mesh.F.data()[i] = out.old_to_new[static_cast<size_t>(mesh.F.data()[i])];
  }
  out.merged_vertices = static_cast<int>(nv - static_cast<Eigen::Index>(kept.size()));
  return out;
}

FaceRemovalResult remove_degenerate_faces(const Mesh& mesh, double relative_area) {
  const std::vector<int> drop = degenerate_faces(mesh, relative_area);  // validates
  return {without_faces(mesh, drop), static_cast<int>(drop.size())};
}

FaceRemovalResult remove_duplicate_faces(const Mesh& mesh) {
  check_faces(mesh, "remove_duplicate_faces");
  const std::vector<int> drop = duplicate_faces(mesh.F);
  return {without_faces(mesh, drop), static_cast<int>(drop.size())};
}

VertexRemovalResult remove_unreferenced_vertices(const Mesh& mesh) {
  check_faces(mesh, "remove_unreferenced_vertices");
  VertexRemovalResult out;
  std::vector<char> used(static_cast<size_t>(mesh.V.rows()), 0);
  for (Eigen::Index i = 0; i < mesh.F.size(); ++i) used[static_cast<size_t>(mesh.F.data()[i])] = 1;
  out.old_to_new.assign(used.size(), -1);
  int n = 0;
  for (size_t v = 0; v < used.size(); ++v) {
    if (used[v]) out.old_to_new[v] = n++;
  }
  out.mesh.V.resize(n, 3);
  for (size_t v = 0; v < used.size(); ++v) {
    if (used[v]) out.mesh.V.row(out.old_to_new[v]) = mesh.V.row(static_cast<Eigen::Index>(v));
  }
  out.mesh.F = mesh.F;
  for (Eigen::Index i = 0; i < out.mesh.F.size(); ++i) {
    out.mesh.F.data()[i] = out.old_to_new[static_cast<size_t>(mesh.F.data()[i])];
  }
  out.removed_vertices = static_cast<int>(mesh.V.rows()) - n;
  return out;
}

OrientResult orient_outward(const Mesh& mesh) {
  check_faces(mesh, "orient_outward");
  const int nf = static_cast<int>(mesh.F.rows());
  // Undirected edge uses (a < b, face, forward = the face runs a -> b), sorted.
  std::vector<std::array<int, 4>> uses;
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int u = mesh.F(f, k), v = mesh.F(f, (k + 1) % 3);
      if (u != v) uses.push_back({std::min(u, v), std::max(u, v), f, u < v ? 1 : 0});
    }
  }
  std::sort(uses.begin(), uses.end());
  // Manifold neighbours: (other face, same direction?) per face, in sorted-edge order.
  std::vector<std::vector<std::array<int, 2>>> nbrs(static_cast<size_t>(nf));
  std::vector<std::array<int, 3>> manifold_edges;  // f, g, same direction
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j][0] == uses[i][0] && uses[j][1] == uses[i][1]) ++j;
    if (j - i == 2 && uses[i][2] != uses[i + 1][2]) {
      const int f = uses[i][2], g = uses[i + 1][2], same = uses[i][3] == uses[i + 1][3] ? 1 : 0;
      nbrs[static_cast<size_t>(f)].push_back({g, same});
      nbrs[static_cast<size_t>(g)].push_back({f, same});
      manifold_edges.push_back({f, g, same});
    }
    i = j;
  }
  std::vector<int> flip(static_cast<size_t>(nf), -1);
  for (int seed = 0; seed < nf; ++seed) {
    if (flip[static_cast<size_t>(seed)] >= 0) continue;
    flip[static_cast<size_t>(seed)] = 0;
    std::deque<int> queue{seed};
    while (!queue.empty()) {
      const int f = queue.front();
      queue.pop_front();
      for (const auto& [g, same] : nbrs[static_cast<size_t>(f)]) {
        if (flip[static_cast<size_t>(g)] >= 0) continue;
        flip[static_cast<size_t>(g)] = flip[static_cast<size_t>(f)] ^ same;
        queue.push_back(g);
      }
    }
  }
  OrientResult out;
  out.mesh = mesh;
  for (int f = 0; f < nf; ++f) {
    if (flip[static_cast<size_t>(f)]) {
      flip_face(out.mesh.F, f);
      ++out.flipped_faces;
    }
  }
  for (const auto& [f, g, same] : manifold_edges) {
    if ((same ^ flip[static_cast<size_t>(f)] ^ flip[static_cast<size_t>(g)]) != 0)
      ++out.conflicting_edges;
  }
  // Outward per component: the sign of its enclosed volume.
  const std::vector<int> comp = face_components(out.mesh.F);
  const int nc = nf > 0 ? *std::max_element(comp.begin(), comp.end()) + 1 : 0;
  std::vector<double> six_volume(static_cast<size_t>(nc), 0.0);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = out.mesh.V.row(out.mesh.F(f, 0)),
                          b = out.mesh.V.row(out.mesh.F(f, 1)),
                          c = out.mesh.V.row(out.mesh.F(f, 2));
    six_volume[static_cast<size_t>(comp[static_cast<size_t>(f)])] += a.dot(b.cross(c));
  }
  for (int c = 0; c < nc; ++c) out.flipped_components += six_volume[static_cast<size_t>(c)] < 0.0;
  for (int f = 0; f < nf; ++f) {
    if (six_volume[static_cast<size_t>(comp[static_cast<size_t>(f)])] < 0.0) {
      flip_face(out.mesh.F, f);
      out.flipped_faces += flip[static_cast<size_t>(f)] ? -1 : 1;
    }
  }
  return out;
}

ComponentResult keep_largest_component(const Mesh& mesh) {
  check_faces(mesh, "keep_largest_component");
  ComponentResult out;
  const std::vector<int> comp = face_components(mesh.F);
  if (comp.empty()) {
    out.mesh = mesh;
    return out;
  }
  const int nc = *std::max_element(comp.begin(), comp.end()) + 1;
  std::vector<int> size(static_cast<size_t>(nc), 0);
  for (int c : comp) ++size[static_cast<size_t>(c)];
  // Components are numbered by lowest face, so the first maximum is the tie-break winner.
  const int best = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<int> drop;
  for (int f = 0; f < static_cast<int>(comp.size()); ++f) {
    if (comp[static_cast<size_t>(f)] != best) drop.push_back(f);
  }
  out.mesh = remove_unreferenced_vertices(without_faces(mesh, drop)).mesh;
  out.removed_components = nc - 1;
  out.removed_faces = static_cast<int>(drop.size());
  return out;
}

RepairResult repair_mesh(const Mesh& mesh, const RepairOptions& options) {
  RepairResult out;
  WeldResult welded = weld_vertices(mesh, {options.weld_tolerance});
  out.report.merged_vertices = welded.merged_vertices;
  FaceRemovalResult degenerate =
      remove_degenerate_faces(welded.mesh, options.degenerate_relative_area);
  out.report.degenerate_faces = degenerate.removed_faces;
  FaceRemovalResult unique = remove_duplicate_faces(degenerate.mesh);
  out.report.duplicate_faces = unique.removed_faces;
  const Eigen::Index before = unique.mesh.V.rows();
  ComponentResult largest = keep_largest_component(unique.mesh);
  out.report.removed_components = largest.removed_components;
  out.report.unreferenced_vertices = static_cast<int>(before - largest.mesh.V.rows());
  OrientResult oriented = orient_outward(largest.mesh);
  out.report.flipped_faces = oriented.flipped_faces;
  out.report.flipped_components = oriented.flipped_components;
  out.report.conflicting_edges = oriented.conflicting_edges;
  out.mesh = std::move(oriented.mesh);
  return out;
}

}  // namespace pm::geo
