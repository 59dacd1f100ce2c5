// Isotropic remeshing (geometry/remesh.h) or edge flips + tangential relaxation projected onto
// the input surface, then the shape tolerance: see surface_prep.h.
#include "recon/tetra/surface_prep.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "geometry/self_intersection.h"
#include "geometry/surface_distance.h"
#include "geometry/topology.h"

namespace pm::tetra {

namespace {

double angle_deg(const Eigen::Vector3d& at, const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  const Eigen::Vector3d u = p - at, v = q - at;
  const double n = u.norm() * v.norm();
  if (!(n > 0.0)) return 0.0;
  return std::acos(std::clamp(u.dot(v) / n, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

double triangle_min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return std::min({angle_deg(a, b, c), angle_deg(b, c, a), angle_deg(c, a, b)});
}

Eigen::Vector3d normal(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return (b - a).cross(c - a);
}

// One pass of flips over the edges in sorted order; a face changed by a flip is not flipped
// again in the same pass. Returns the number of flips.
int flip_pass(const geo::MatX3d& V, geo::MatX3i& F, double max_dihedral_deg) {
  const int nf = static_cast<int>(F.rows());
  // Half-edges (min, max, face), sorted: the two faces of each manifold edge are adjacent rows.
  std::vector<std::array<int, 3>> half;
  half.reserve(3 * nf);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      half.push_back({std::min(a, b), std::max(a, b), f});
    }
  std::sort(half.begin(), half.end());
  std::vector<std::vector<int>> neighbors = geo::vertex_neighbors(F, static_cast<int>(V.rows()));
  std::vector<char> touched(nf, 0);
  const double cos_limit = std::cos(max_dihedral_deg * std::numbers::pi / 180.0);
  auto vec = [&](int i) { return Eigen::Vector3d(V.row(i).transpose()); };
  int flips = 0;
  for (std::size_t i = 0; i + 1 < half.size(); ++i) {
    if (half[i][0] != half[i + 1][0] || half[i][1] != half[i + 1][1]) continue;
    if (i + 2 < half.size() && half[i + 2][0] == half[i][0] && half[i + 2][1] == half[i][1]) continue;
    int f1 = half[i][2], f2 = half[i + 1][2];
    if (touched[f1] || touched[f2]) continue;
    // Orient: f1 holds the directed edge a -> b, f2 holds b -> a.
    int a = -1, b = -1, c = -1, d = -1;
    for (int k = 0; k < 3; ++k)
      if (std::min(F(f1, k), F(f1, (k + 1) % 3)) == half[i][0] && std::max(F(f1, k), F(f1, (k + 1) % 3)) == half[i][1]) {
        a = F(f1, k), b = F(f1, (k + 1) % 3), c = F(f1, (k + 2) % 3);
      }
    for (int k = 0; k < 3; ++k)
      if (F(f2, k) != a && F(f2, k) != b) d = F(f2, k);
    if (a < 0 || d < 0 || c == d) continue;
    if (neighbors[a].size() <= 3 || neighbors[b].size() <= 3) continue;
    if (std::binary_search(neighbors[c].begin(), neighbors[c].end(), d)) continue;
    const Eigen::Vector3d pa = vec(a), pb = vec(b), pc = vec(c), pd = vec(d);
    const Eigen::Vector3d n1 = normal(pa, pb, pc), n2 = normal(pb, pa, pd);
    if (!(n1.norm() > 0.0 && n2.norm() > 0.0) || n1.dot(n2) < cos_limit * n1.norm() * n2.norm()) continue;
    const Eigen::Vector3d m1 = normal(pa, pd, pc), m2 = normal(pb, pc, pd);
    if (m1.dot(n1) <= 0.0 || m2.dot(n1) <= 0.0 || m1.dot(m2) < cos_limit * m1.norm() * m2.norm()) continue;
    const double before = std::min(triangle_min_angle(pa, pb, pc), triangle_min_angle(pb, pa, pd));
    const double after = std::min(triangle_min_angle(pa, pd, pc), triangle_min_angle(pb, pc, pd));
    if (after <= before + 1e-9) continue;
    F.row(f1) << a, d, c;
    F.row(f2) << b, c, d;
    touched[f1] = touched[f2] = 1;
    auto erase = [&](int u, int v) {
      auto& list = neighbors[u];
      list.erase(std::lower_bound(list.begin(), list.end(), v));
    };
    auto insert = [&](int u, int v) {
      auto& list = neighbors[u];
      list.insert(std::lower_bound(list.begin(), list.end(), v), v);
    };
    erase(a, b), erase(b, a), insert(c, d), insert(d, c);
    ++flips;
  }
  return flips;
}

// Tangential relaxation toward the area-weighted one-ring centroid, projected onto `target`.
geo::MatX3d relax(const geo::Mesh& mesh, const std::vector<std::vector<int>>& vertex_faces,
                  const geo::SurfaceDistance& target, double step) {
  const geo::MatX3d normals = geo::vertex_normals(mesh);
  geo::MatX3d out = mesh.V;
  parallel_for(mesh.V.rows(), 256, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t v = begin; v < end; ++v) {
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      double area = 0.0;
      for (int f : vertex_faces[v]) {
        const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
        const double w = 0.5 * normal(a, b, c).norm();
        centroid += w * (a + b + c) / 3.0;
        area += w;
      }
      if (!(area > 0.0)) continue;
      const Eigen::Vector3d x = mesh.V.row(v);
      Eigen::Vector3d offset = centroid / area - x;
      const Eigen::Vector3d n = normals.row(v);
      offset -= offset.dot(n) * n;
      out.row(v) = target.closest(x + step * offset).point.transpose();
    }
  });
  return out;
}

}  // namespace

const char* to_string(SurfacePrepMethod method) {
  return method == SurfacePrepMethod::remesh ? "remesh" : "relax";
}

geo::Mesh prepare_surface(const geo::Mesh& mesh, const SurfacePrepOptions& options, SurfacePrepReport* report) {
  if (mesh.F.rows() == 0 || mesh.V.rows() == 0) throw InputError("prepare_surface: empty mesh");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows()) throw InputError("prepare_surface: face index out of range");
  if (!(options.relax_step >= 0.0 && options.relax_step <= 1.0) || options.iterations < 0 || !(options.max_hausdorff > 0.0))
    throw InputError("prepare_surface: relax_step must be in [0, 1], iterations >= 0 and max_hausdorff > 0");
  SurfacePrepReport r;
  r.method = options.method;
  r.vertices_before = static_cast<int>(mesh.V.rows());
  r.min_angle_before_deg = geo::min_triangle_angle_deg(mesh);
  geo::Mesh out;
  if (options.method == SurfacePrepMethod::remesh) {
    geo::RemeshReport rr;
    try {
      out = geo::remesh_isotropic(mesh, options.remesh, &rr);
    } catch (const InputError&) {
      // Valid for meshing but not for the remeshing (e.g. genus > 0): mesh it as given.
      r.reverted = true;
      r.vertices_after = r.vertices_before;
      r.min_angle_after_deg = r.min_angle_before_deg;
      if (report) *report = r;
      return mesh;
    }
    if (std::max(rr.distance_to_input, rr.distance_from_input) > options.max_hausdorff &&
        options.remesh.feature_tolerance <= 0.0) {
      // Beyond the shape tolerance (a thin tip or a spike cut off): again, with the input vertices
      // left farther than half the tolerance pinned in place.
      geo::RemeshOptions pinned = options.remesh;
      pinned.feature_tolerance = 0.5 * options.max_hausdorff;
      geo::RemeshReport pr;
      geo::Mesh retry = geo::remesh_isotropic(mesh, pinned, &pr);
      if (std::max(pr.distance_to_input, pr.distance_from_input) <= options.max_hausdorff) out = std::move(retry), rr = pr;
    }
    r.flips = rr.flips, r.splits = rr.splits, r.collapses = rr.collapses;
    r.target_edge_length = rr.target_edge_length;
    r.distance_to_input = rr.distance_to_input, r.distance_from_input = rr.distance_from_input;
    r.mean_distance = rr.mean_distance;
  } else {
    const geo::SurfaceDistance input(mesh.V, mesh.F);
    out = mesh;
    for (int it = 0; it < options.iterations; ++it) {
      if (options.flip_max_dihedral_deg > 0.0) r.flips += flip_pass(out.V, out.F, options.flip_max_dihedral_deg);
      if (options.relax_step > 0.0)
        out.V = relax(out, geo::vertex_faces(out.F, static_cast<int>(out.V.rows())), input, options.relax_step);
    }
    const geo::SampledDistance to = geo::sampled_distance(out, mesh), from = geo::sampled_distance(mesh, out);
    r.distance_to_input = to.max, r.distance_from_input = from.max;
    r.mean_distance = 0.5 * (to.mean + from.mean);
  }
  r.hausdorff = std::max(r.distance_to_input, r.distance_from_input);
  if (r.hausdorff > options.max_hausdorff || !geo::check_mesh(out).fe_ready()) {
    out = mesh;
    r.reverted = true;
  }
  r.vertices_after = static_cast<int>(out.V.rows());
  r.min_angle_after_deg = geo::min_triangle_angle_deg(out);
  const double v0 = geo::signed_volume(mesh);
  r.volume_change = v0 != 0.0 ? (geo::signed_volume(out) - v0) / v0 : 0.0;
  if (report) *report = r;
  return out;
}

}  // namespace pm::tetra
