// Isotropic remeshing (split / collapse / flip / relax / project): see remesh.h.
#include "geometry/remesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/surface_distance.h"

namespace pm::geo {

namespace {

using Vec3 = Eigen::Vector3d;
using Face = std::array<int, 3>;

double angle_deg(const Vec3& at, const Vec3& p, const Vec3& q) {
  const Vec3 u = p - at, v = q - at;
  const double n = u.norm() * v.norm();
  if (!(n > 0.0)) return 0.0;
  return std::acos(std::clamp(u.dot(v) / n, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

double triangle_min_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
  return std::min({angle_deg(a, b, c), angle_deg(b, c, a), angle_deg(c, a, b)});
}

Vec3 normal(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a); }

// The surface being remeshed: positions, faces (dead ones flagged) and the alive faces around
// each vertex. A closed manifold throughout, so the valence of v is vf[v].size().
class Surface {
public:
  std::vector<Vec3> P;
  std::vector<Face> F;
  std::vector<char> face_alive;
  std::vector<std::vector<int>> vf;
  int alive_vertices = 0;

  // The faces holding the directed edges a -> b and b -> a (-1 if none).
  std::array<int, 2> edge_faces(int a, int b) const {
    std::array<int, 2> out{-1, -1};
    for (int f : vf[a])
      for (int k = 0; k < 3; ++k) {
        if (F[f][k] == a && F[f][(k + 1) % 3] == b) out[0] = f;
        if (F[f][k] == b && F[f][(k + 1) % 3] == a) out[1] = f;
      }
    return out;
  }
  static int opposite(const Face& f, int a, int b) {
    for (int v : f)
      if (v != a && v != b) return v;
    return -1;
  }
  std::vector<int> neighbors(int v) const {
    std::vector<int> out;
    for (int f : vf[v])
      for (int u : F[f])
        if (u != v) out.push_back(u);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  int valence(int v) const { return static_cast<int>(vf[v].size()); }
  Vec3 face_normal(const Face& f) const { return normal(P[f[0]], P[f[1]], P[f[2]]); }
  int add_face(const Face& f) {
    F.push_back(f);
    face_alive.push_back(1);
    for (int v : f) vf[v].push_back(static_cast<int>(F.size()) - 1);
    return static_cast<int>(F.size()) - 1;
  }
  void remove_incidence(int v, int f) { vf[v].erase(std::find(vf[v].begin(), vf[v].end(), f)); }
  // Current undirected edges (a < b), sorted.
  std::vector<std::array<int, 2>> edges() const {
    std::vector<std::array<int, 2>> out;
    for (std::size_t f = 0; f < F.size(); ++f)
      if (face_alive[f])
        for (int k = 0; k < 3; ++k) {
          const int a = F[f][k], b = F[f][(k + 1) % 3];
          if (a < b) out.push_back({a, b});  // each edge once: from the face holding a -> b, a < b
        }
    std::sort(out.begin(), out.end());
    return out;
  }
};

// Throws unless F is a closed, manifold, consistently oriented, connected genus-0 surface.
void check_input(const Mesh& mesh) {
  if (mesh.F.rows() == 0 || mesh.V.rows() == 0) throw InputError("remesh: empty mesh");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows()) throw InputError("remesh: face index out of range");
  if (!mesh.V.allFinite()) throw InputError("remesh: non-finite vertex position");
  std::vector<std::array<int, 3>> directed;  // (a, b, face)
  for (int f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      if (a == b) throw InputError("remesh: face " + std::to_string(f) + " repeats a vertex");
      directed.push_back({a, b, f});
    }
  std::sort(directed.begin(), directed.end());
  for (std::size_t i = 0; i + 1 < directed.size(); ++i)
    if (directed[i][0] == directed[i + 1][0] && directed[i][1] == directed[i + 1][1])
      throw InputError("remesh: not a consistently oriented manifold (edge in two faces the same way)");
  for (const auto& e : directed)
    if (!std::binary_search(directed.begin(), directed.end(), std::array<int, 3>{e[1], e[0], -1},
                            [](const auto& x, const auto& y) { return x[0] != y[0] ? x[0] < y[0] : x[1] < y[1]; }))
      throw InputError("remesh: not closed (boundary edge " + std::to_string(e[0]) + "-" + std::to_string(e[1]) + ")");
  // Vertex manifold: the faces around each vertex form one fan (walk a -> next around the vertex).
  std::vector<std::vector<int>> vf(static_cast<std::size_t>(mesh.V.rows()));
  for (int f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) vf[mesh.F(f, k)].push_back(f);
  int referenced = 0;
  for (std::size_t v = 0; v < vf.size(); ++v) {
    if (vf[v].empty()) continue;
    ++referenced;
    // Link edges (next, prev) of v in each face; one cycle iff walking from one covers them all.
    std::vector<std::array<int, 2>> link;
    for (int f : vf[v])
      for (int k = 0; k < 3; ++k)
        if (mesh.F(f, k) == static_cast<int>(v)) link.push_back({mesh.F(f, (k + 1) % 3), mesh.F(f, (k + 2) % 3)});
    std::sort(link.begin(), link.end());
    std::size_t steps = 0;
    int at = link[0][0];
    do {
      auto it = std::lower_bound(link.begin(), link.end(), std::array<int, 2>{at, -1});
      if (it == link.end() || (*it)[0] != at) throw InputError("remesh: not manifold at vertex " + std::to_string(v));
      at = (*it)[1];
      ++steps;
    } while (at != link[0][0] && steps <= link.size());
    if (steps != link.size()) throw InputError("remesh: not manifold at vertex " + std::to_string(v));
  }
  // Connected (faces across edges) and Euler characteristic 2.
  std::vector<int> seen(static_cast<std::size_t>(mesh.F.rows()), 0), stack{0};
  seen[0] = 1;
  int reached = 1;
  while (!stack.empty()) {
    const int f = stack.back();
    stack.pop_back();
    for (int k = 0; k < 3; ++k)
      for (int g : vf[mesh.F(f, k)])
        if (!seen[g]) seen[g] = 1, ++reached, stack.push_back(g);
  }
  if (reached != mesh.F.rows()) throw InputError("remesh: more than one component");
  const long chi = referenced - static_cast<long>(directed.size() / 2) + mesh.F.rows();
  if (chi != 2) throw InputError("remesh: genus " + std::to_string((2 - chi) / 2) + ", expected 0");
}

class Remesher {
public:
  Remesher(const Mesh& input, const SurfaceDistance& target, const RemeshOptions& options, double L,
           const std::vector<char>& pinned)
      : pinned_(pinned), target_(target), options_(options), high_(4.0 / 3.0 * L), low_(4.0 / 5.0 * L),
        cos_flat_(std::cos(options.flip_max_dihedral_deg * std::numbers::pi / 180.0)) {
    s_.P.resize(static_cast<std::size_t>(input.V.rows()));
    for (Eigen::Index v = 0; v < input.V.rows(); ++v) s_.P[v] = input.V.row(v).transpose();
    s_.vf.resize(s_.P.size());
    for (Eigen::Index f = 0; f < input.F.rows(); ++f) s_.add_face({input.F(f, 0), input.F(f, 1), input.F(f, 2)});
    vertex_alive_.assign(s_.P.size(), 0);
    for (std::size_t v = 0; v < s_.P.size(); ++v) vertex_alive_[v] = !s_.vf[v].empty();
    s_.alive_vertices = static_cast<int>(std::count(vertex_alive_.begin(), vertex_alive_.end(), 1));
  }

  void run(RemeshReport& r) {
    for (int it = 0; it < options_.iterations; ++it) {
      for (int pass = 0; pass < 8; ++pass) {
        const int n = split_pass();
        r.splits += n;
        if (n == 0) break;
      }
      r.collapses += collapse_pass();
      r.flips += flip_pass(false);
      relax_and_project();
    }
    if (options_.final_angle_flips)
      for (int pass = 0; pass < 3; ++pass) {
        const int n = flip_pass(true);
        r.flips += n;
        if (n == 0) break;
      }
  }

  Mesh result() const {
    std::vector<int> index(s_.P.size(), -1);
    int nv = 0;
    for (std::size_t v = 0; v < s_.P.size(); ++v)
      if (vertex_alive_[v] && !s_.vf[v].empty()) index[v] = nv++;
    Mesh out;
    out.V.resize(nv, 3);
    for (std::size_t v = 0; v < s_.P.size(); ++v)
      if (index[v] >= 0) out.V.row(index[v]) = s_.P[v].transpose();
    const int nf = static_cast<int>(std::count(s_.face_alive.begin(), s_.face_alive.end(), 1));
    out.F.resize(nf, 3);
    int row = 0;
    for (std::size_t f = 0; f < s_.F.size(); ++f)
      if (s_.face_alive[f]) out.F.row(row++) << index[s_.F[f][0]], index[s_.F[f][1]], index[s_.F[f][2]];
    return out;
  }

private:
  Vec3 project(const Vec3& x) const { return target_.closest(x).point; }

  int split_pass() {
    int count = 0;
    for (const auto& [a, b] : s_.edges()) {
      if ((s_.P[a] - s_.P[b]).norm() <= high_) continue;
      const auto [f1, f2] = s_.edge_faces(a, b);
      PELVIMESH_ASSERT(f1 >= 0 && f2 >= 0);
      const int c = Surface::opposite(s_.F[f1], a, b), d = Surface::opposite(s_.F[f2], a, b);
      const int m = static_cast<int>(s_.P.size());
      s_.P.push_back(project(0.5 * (s_.P[a] + s_.P[b])));
      s_.vf.emplace_back();
      vertex_alive_.push_back(1);
      pinned_.push_back(0);
      ++s_.alive_vertices;
      // (a, b, c) -> (a, m, c) + (m, b, c); (b, a, d) -> (b, m, d) + (m, a, d).
      s_.remove_incidence(b, f1);
      s_.F[f1] = {a, m, c};
      s_.remove_incidence(a, f2);
      s_.F[f2] = {b, m, d};
      s_.vf[m].push_back(f1);
      s_.vf[m].push_back(f2);
      s_.add_face({m, b, c});
      s_.add_face({m, a, d});
      ++count;
    }
    return count;
  }

  int collapse_pass() {
    int count = 0;
    for (const auto& [a, b] : s_.edges()) {
      if (!vertex_alive_[a] || !vertex_alive_[b] || s_.alive_vertices <= 4) continue;
      if ((s_.P[a] - s_.P[b]).norm() >= low_) continue;
      const auto [f1, f2] = s_.edge_faces(a, b);
      if (f1 < 0 || f2 < 0) continue;  // the edge went away with an earlier collapse
      const int c = Surface::opposite(s_.F[f1], a, b), d = Surface::opposite(s_.F[f2], a, b);
      if (s_.valence(c) <= 3 || s_.valence(d) <= 3) continue;
      const std::vector<int> na = s_.neighbors(a), nb = s_.neighbors(b);
      std::vector<int> common;
      std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
      if (common.size() != 2) continue;  // link condition
      if (pinned_[a] && pinned_[b]) continue;
      // `gone` collapses into `keep`, which moves to p (a pinned vertex keeps its place).
      const int keep = pinned_[a] ? a : b, gone = keep == a ? b : a;
      const Vec3 p = pinned_[keep] ? s_.P[keep] : project(0.5 * (s_.P[a] + s_.P[b]));
      bool ok = true;
      for (int u : na) ok = ok && (u == b || (s_.P[u] - p).norm() <= high_);
      for (int u : nb) ok = ok && (u == a || (s_.P[u] - p).norm() <= high_);
      if (!ok) continue;
      // Faces that stay (all of a's and b's but f1, f2): their normals must not turn by > 90 deg,
      // and the old positions of a and b must stay within collapse_tolerance of them.
      double dist_a = std::numeric_limits<double>::infinity(), dist_b = dist_a;
      for (int v : {a, b})
        for (int f : s_.vf[v]) {
          if (f == f1 || f == f2 || !ok) continue;
          Face g = s_.F[f];
          for (int& x : g)
            if (x == a || x == b) x = -1;
          const Vec3 before = s_.face_normal(s_.F[f]);
          auto at = [&](int x) { return x < 0 ? p : s_.P[x]; };
          const Vec3 after = normal(at(g[0]), at(g[1]), at(g[2]));
          ok = before.dot(after) > 0.0 && after.norm() > 0.0;
          dist_a = std::min(dist_a, (closest_point_on_triangle(s_.P[a], at(g[0]), at(g[1]), at(g[2])) - s_.P[a]).norm());
          dist_b = std::min(dist_b, (closest_point_on_triangle(s_.P[b], at(g[0]), at(g[1]), at(g[2])) - s_.P[b]).norm());
        }
      if (options_.collapse_tolerance > 0.0 && std::max(dist_a, dist_b) > options_.collapse_tolerance) continue;
      if (!ok) continue;
      for (int f : {f1, f2}) {
        s_.face_alive[f] = 0;
        for (int v : s_.F[f]) s_.remove_incidence(v, f);
      }
      for (int f : s_.vf[gone]) {
        for (int& x : s_.F[f])
          if (x == gone) x = keep;
        s_.vf[keep].push_back(f);
      }
      std::sort(s_.vf[keep].begin(), s_.vf[keep].end());
      s_.vf[gone].clear();
      vertex_alive_[gone] = 0;
      --s_.alive_vertices;
      s_.P[keep] = p;
      ++count;
    }
    return count;
  }

  // Valence flips (by_angle false) or smallest-angle flips (by_angle true).
  int flip_pass(bool by_angle) {
    int count = 0;
    for (const auto& [a, b] : s_.edges()) {
      const auto [f1, f2] = s_.edge_faces(a, b);
      if (f1 < 0 || f2 < 0) continue;
      const int c = Surface::opposite(s_.F[f1], a, b), d = Surface::opposite(s_.F[f2], a, b);
      if (c == d || s_.valence(a) <= 3 || s_.valence(b) <= 3) continue;
      const std::vector<int> nc = s_.neighbors(c);
      if (std::binary_search(nc.begin(), nc.end(), d)) continue;
      const Vec3 &pa = s_.P[a], &pb = s_.P[b], &pc = s_.P[c], &pd = s_.P[d];
      if (by_angle) {
        const double before = std::min(triangle_min_angle(pa, pb, pc), triangle_min_angle(pb, pa, pd));
        const double after = std::min(triangle_min_angle(pa, pd, pc), triangle_min_angle(pb, pc, pd));
        if (after <= before + 1e-9) continue;
      } else {
        auto dev = [](int val) { return (val - 6) * (val - 6); };
        const int va = s_.valence(a), vb = s_.valence(b), vc = s_.valence(c), vd = s_.valence(d);
        const int before = dev(va) + dev(vb) + dev(vc) + dev(vd);
        const int after = dev(va - 1) + dev(vb - 1) + dev(vc + 1) + dev(vd + 1);
        if (after >= before) continue;
      }
      const Vec3 n1 = normal(pa, pb, pc), n2 = normal(pb, pa, pd);
      const Vec3 m1 = normal(pa, pd, pc), m2 = normal(pb, pc, pd);
      auto flat = [&](const Vec3& x, const Vec3& y) {
        return x.norm() > 0.0 && y.norm() > 0.0 && x.dot(y) >= cos_flat_ * x.norm() * y.norm();
      };
      if (!flat(n1, n2) || !flat(m1, m2) || m1.dot(n1 + n2) <= 0.0 || m2.dot(n1 + n2) <= 0.0) continue;
      // (a, b, c), (b, a, d) -> (a, d, c), (b, c, d).
      s_.F[f1] = {a, d, c};
      s_.F[f2] = {b, c, d};
      s_.remove_incidence(b, f1);
      s_.remove_incidence(a, f2);
      s_.vf[d].push_back(f1);
      s_.vf[c].push_back(f2);
      ++count;
    }
    return count;
  }

  void relax_and_project() {
    const std::vector<Vec3> P0 = s_.P;
    parallel_for(static_cast<std::ptrdiff_t>(P0.size()), 128, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
      for (std::ptrdiff_t v = begin; v < end; ++v) {
        if (!vertex_alive_[v] || pinned_[v] || s_.vf[v].empty()) continue;
        Vec3 centroid = Vec3::Zero(), n = Vec3::Zero();
        double area = 0.0;
        for (int f : s_.vf[v]) {
          const Face& t = s_.F[f];
          const Vec3 fn = normal(P0[t[0]], P0[t[1]], P0[t[2]]);
          const double w = 0.5 * fn.norm();
          centroid += w * (P0[t[0]] + P0[t[1]] + P0[t[2]]) / 3.0;
          area += w;
          n += fn;
        }
        if (!(area > 0.0) || !(n.norm() > 0.0)) continue;
        n.normalize();
        Vec3 offset = centroid / area - P0[v];
        offset -= offset.dot(n) * n;
        s_.P[v] = project(P0[v] + options_.relax_step * offset);
      }
    });
  }

  Surface s_;
  std::vector<char> vertex_alive_, pinned_;
  const SurfaceDistance& target_;
  RemeshOptions options_;
  double high_, low_, cos_flat_;
};

}  // namespace

double min_triangle_angle_deg(const Mesh& mesh) {
  double out = 180.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    out = std::min(out, triangle_min_angle(mesh.V.row(mesh.F(f, 0)).transpose(), mesh.V.row(mesh.F(f, 1)).transpose(),
                                           mesh.V.row(mesh.F(f, 2)).transpose()));
  return out;
}

SampledDistance sampled_distance(const Mesh& from, const Mesh& to) {
  const SurfaceDistance d(to.V, to.F);
  MatX3d samples(from.V.rows() + 4 * from.F.rows(), 3);
  samples.topRows(from.V.rows()) = from.V;
  for (Eigen::Index f = 0; f < from.F.rows(); ++f) {
    const Vec3 a = from.V.row(from.F(f, 0)), b = from.V.row(from.F(f, 1)), c = from.V.row(from.F(f, 2));
    const Eigen::Index row = from.V.rows() + 4 * f;
    samples.row(row) = ((a + b + c) / 3.0).transpose();
    samples.row(row + 1) = (0.5 * (a + b)).transpose();
    samples.row(row + 2) = (0.5 * (b + c)).transpose();
    samples.row(row + 3) = (0.5 * (c + a)).transpose();
  }
  const Eigen::VectorXd dist = d.distances(samples);
  return {dist.maxCoeff(), dist.mean()};
}

Mesh remesh_isotropic(const Mesh& mesh, const RemeshOptions& options, RemeshReport* report) {
  if (!(options.target_edge_length >= 0.0) || options.iterations < 0 ||
      !(options.relax_step >= 0.0 && options.relax_step <= 1.0) ||
      !(options.flip_max_dihedral_deg > 0.0 && options.flip_max_dihedral_deg <= 180.0) ||
      !(options.feature_tolerance >= 0.0) || options.max_rounds < 1 || !(options.collapse_tolerance >= 0.0))
    throw InputError("remesh: options out of range (target_edge_length >= 0, iterations >= 0, relax_step in [0, 1], "
                     "flip_max_dihedral_deg in (0, 180], feature_tolerance >= 0, max_rounds >= 1, collapse_tolerance >= 0)");
  check_input(mesh);
  RemeshReport r;
  r.vertices_before = static_cast<int>(mesh.V.rows());
  r.min_angle_before_deg = min_triangle_angle_deg(mesh);
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    area += 0.5 * normal(mesh.V.row(mesh.F(f, 0)), mesh.V.row(mesh.F(f, 1)), mesh.V.row(mesh.F(f, 2))).norm();
  const double L = options.target_edge_length > 0.0
                       ? options.target_edge_length
                       : std::sqrt(2.0 * area / (std::sqrt(3.0) * static_cast<double>(mesh.V.rows())));
  if (!(L > 0.0)) throw InputError("remesh: the surface has zero area");
  r.target_edge_length = L;
  const SurfaceDistance target(mesh.V, mesh.F);
  // Rounds: input vertices left farther than feature_tolerance from the result (the tips of
  // spikes and creases that the isotropic triangles cut) are pinned and the remeshing restarts.
  std::vector<char> pinned(static_cast<std::size_t>(mesh.V.rows()), 0);
  Mesh out;
  for (int round = 0;; ++round) {
    RemeshReport counts;
    Remesher remesher(mesh, target, options, L, pinned);
    remesher.run(counts);
    out = remesher.result();
    r.splits = counts.splits, r.collapses = counts.collapses, r.flips = counts.flips;
    if (!(options.feature_tolerance > 0.0) || round + 1 >= options.max_rounds) break;
    const Eigen::VectorXd d = SurfaceDistance(out.V, out.F).distances(mesh.V);
    int added = 0;
    for (Eigen::Index v = 0; v < d.size(); ++v)
      if (d[v] > options.feature_tolerance && !pinned[v]) pinned[v] = 1, ++added;
    if (added == 0) break;
  }
  r.pinned = static_cast<int>(std::count(pinned.begin(), pinned.end(), 1));
  r.vertices_after = static_cast<int>(out.V.rows());
  r.min_angle_after_deg = min_triangle_angle_deg(out);
  const SampledDistance to = sampled_distance(out, mesh), from = sampled_distance(mesh, out);
  r.distance_to_input = to.max, r.distance_from_input = from.max;
  r.mean_distance = 0.5 * (to.mean + from.mean);
  if (report) *report = r;
  return out;
}

}  // namespace pm::geo
