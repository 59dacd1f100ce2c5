// Flips and interior-node smoothing that raise the lowest SICN: see tet_improve.h.
#include "recon/tetra/tet_improve.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"

namespace pm::tetra {

namespace {

using Tet = std::array<int, 4>;
constexpr double kMinGain = 1e-6;  // an operation must raise the local minimum by at least this

// The mutable mesh: tets with a liveness flag, node -> incident live tets, cached SICN.
class Work {
public:
  explicit Work(TetMesh& mesh) : V_(mesh.V), node_tets_(static_cast<std::size_t>(mesh.V.rows())) {
    const Eigen::Index n = mesh.T.rows();
    for (Eigen::Index t = 0; t < n; ++t) {
      Tet tet;
      for (int k = 0; k < 4; ++k) {
        tet[k] = mesh.T(t, k);
        if (tet[k] < 0 || tet[k] >= V_.rows()) throw InputError("improve_tets: tet index out of range");
      }
      add(tet, mesh.region.empty() ? 0 : mesh.region[t]);
    }
    mark_boundary();
  }

  double sicn(const Tet& t) const {
    return tet_sicn(V_.row(t[0]).transpose(), V_.row(t[1]).transpose(), V_.row(t[2]).transpose(),
                    V_.row(t[3]).transpose());
  }
  int add(const Tet& t, int region) {
    const int id = static_cast<int>(tets_.size());
    tets_.push_back(t);
    region_.push_back(region);
    alive_.push_back(1);
    quality_.push_back(sicn(t));
    for (int v : t) node_tets_[v].push_back(id);
    return id;
  }
  void kill(int id) {
    alive_[id] = 0;
    for (int v : tets_[id]) {
      auto& list = node_tets_[v];
      list.erase(std::find(list.begin(), list.end(), id));
    }
  }

  // Faces of exactly one tet are the boundary; their nodes are fixed.
  void mark_boundary() {
    std::vector<std::array<int, 3>> faces;
    for (const Tet& t : tets_)
      for (int skip = 0; skip < 4; ++skip) {
        std::array<int, 3> f;
        int m = 0;
        for (int k = 0; k < 4; ++k)
          if (k != skip) f[m++] = t[k];
        std::sort(f.begin(), f.end());
        faces.push_back(f);
      }
    std::sort(faces.begin(), faces.end());
    fixed_.assign(V_.rows(), 0);
    for (std::size_t i = 0; i < faces.size();) {
      std::size_t j = i;
      while (j < faces.size() && faces[j] == faces[i]) ++j;
      if (j - i == 1)
        for (int v : faces[i]) fixed_[v] = 1;
      i = j;
    }
  }

  // Live tets holding all of `nodes`, ascending.
  std::vector<int> tets_with(std::initializer_list<int> nodes) const {
    std::vector<int> out;
    for (int id : node_tets_[*nodes.begin()]) {
      bool all = true;
      for (int v : nodes) all = all && std::find(tets_[id].begin(), tets_[id].end(), v) != tets_[id].end();
      if (all) out.push_back(id);
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  geo::MatX3d& V_;
  std::vector<Tet> tets_;
  std::vector<int> region_;
  std::vector<char> alive_;
  std::vector<double> quality_;
  std::vector<std::vector<int>> node_tets_;
  std::vector<char> fixed_;
};

struct Candidate {
  double quality = -std::numeric_limits<double>::infinity();
  std::vector<int> removed;
  std::vector<Tet> added;
};

bool one_region(const Work& w, const std::vector<int>& ids) {
  for (int id : ids)
    if (w.region_[id] != w.region_[ids[0]]) return false;
  return true;
}

double min_quality(const Work& w, const std::vector<int>& ids) {
  double q = std::numeric_limits<double>::infinity();
  for (int id : ids) q = std::min(q, w.quality_[id]);
  return q;
}

// Edge removal of interior edge (a, b): the ring r of tets (a, b, r_i, r_i+1) around it is
// retriangulated (best min-SICN triangulation of the ring polygon, dynamic programming), each
// ring triangle (r_i, r_k, r_j) giving tets (r_i, r_k, r_j, b) and (r_j, r_k, r_i, a).
Candidate edge_removal(const Work& w, int a, int b, int max_ring) {
  Candidate c;
  const std::vector<int> ids = w.tets_with({a, b});
  const int n = static_cast<int>(ids.size());
  if (n < 3 || n > max_ring || !one_region(w, ids)) return c;
  // Each tet (a, b, x, y) positively oriented gives the ring step x -> y.
  std::vector<std::array<int, 2>> steps;
  for (int id : ids) {
    std::array<int, 2> rest;
    int m = 0;
    for (int v : w.tets_[id])
      if (v != a && v != b) rest[m++] = v;
    const Tet probe{a, b, rest[0], rest[1]};
    if (w.sicn(probe) < 0) std::swap(rest[0], rest[1]);
    steps.push_back(rest);
  }
  std::vector<int> ring{steps[0][0]};
  for (int i = 0; i < n; ++i) {
    const auto it = std::find_if(steps.begin(), steps.end(), [&](const auto& s) { return s[0] == ring.back(); });
    if (it == steps.end()) return c;  // open ring: a boundary edge
    ring.push_back((*it)[1]);
  }
  if (ring.back() != ring.front()) return c;
  ring.pop_back();
  std::vector<int> sorted_ring = ring;
  std::sort(sorted_ring.begin(), sorted_ring.end());
  if (std::adjacent_find(sorted_ring.begin(), sorted_ring.end()) != sorted_ring.end()) return c;

  const double inf = std::numeric_limits<double>::infinity();
  auto pair_quality = [&](int i, int k, int j) {
    return std::min(w.sicn({ring[i], ring[k], ring[j], b}), w.sicn({ring[j], ring[k], ring[i], a}));
  };
  std::vector<std::vector<double>> best(n, std::vector<double>(n, inf));
  std::vector<std::vector<int>> split(n, std::vector<int>(n, -1));
  for (int len = 2; len < n; ++len)
    for (int i = 0; i + len < n; ++i) {
      const int j = i + len;
      best[i][j] = -inf;
      for (int k = i + 1; k < j; ++k) {
        const double q = std::min({best[i][k], best[k][j], pair_quality(i, k, j)});
        if (q > best[i][j]) {
          best[i][j] = q;
          split[i][j] = k;
        }
      }
    }
  c.quality = best[0][n - 1];
  c.removed = ids;
  std::vector<std::array<int, 2>> stack{{0, n - 1}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    if (j - i < 2) continue;
    const int k = split[i][j];
    c.added.push_back({ring[i], ring[k], ring[j], b});
    c.added.push_back({ring[j], ring[k], ring[i], a});
    stack.push_back({i, k});
    stack.push_back({k, j});
  }
  return c;
}

// 2-3 flip of the interior face of tet `id` opposite its node `skip`: tets (f, d) and (f, e)
// become (e, d, f0, f1), (e, d, f1, f2), (e, d, f2, f0).
Candidate flip_23(const Work& w, int id, int skip) {
  Candidate c;
  const Tet& t = w.tets_[id];
  const int d = t[skip];
  // Face (f0, f1, f2) oriented so that (f0, f1, f2, d) is positive.
  std::array<int, 3> f;
  int m = 0;
  for (int k = 0; k < 4; ++k)
    if (k != skip) f[m++] = t[k];
  if (w.sicn({f[0], f[1], f[2], d}) < 0) std::swap(f[1], f[2]);
  std::vector<int> ids = w.tets_with({f[0], f[1], f[2]});
  if (ids.size() != 2) return c;  // a boundary face
  if (!one_region(w, ids)) return c;
  const int other = ids[0] == id ? ids[1] : ids[0];
  int e = -1;
  for (int v : w.tets_[other])
    if (v != f[0] && v != f[1] && v != f[2]) e = v;
  PELVIMESH_ASSERT(e >= 0);
  if (!w.tets_with({d, e}).empty()) return c;
  c.removed = {id, other};
  std::sort(c.removed.begin(), c.removed.end());
  c.quality = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const Tet n{e, d, f[k], f[(k + 1) % 3]};
    c.quality = std::min(c.quality, w.sicn(n));
    c.added.push_back(n);
  }
  return c;
}

void apply(Work& w, const Candidate& c, TetImproveStats& stats) {
  const int region = w.region_[c.removed[0]];
  for (int id : c.removed) w.kill(id);
  for (const Tet& t : c.added) w.add(t, region);
  if (c.removed.size() == 2 && c.added.size() == 3) ++stats.flips_23;
  else ++stats.edge_removals;
}

// Tries every flip around live tet `id`; applies the best one if it raises the local minimum.
bool improve_by_flip(Work& w, int id, const TetImproveOptions& options, TetImproveStats& stats) {
  Candidate best;
  const Tet t = w.tets_[id];
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      Candidate c = edge_removal(w, t[i], t[j], options.max_edge_ring);
      if (c.quality > best.quality) best = std::move(c);
    }
  for (int skip = 0; skip < 4; ++skip) {
    Candidate c = flip_23(w, id, skip);
    if (c.quality > best.quality) best = std::move(c);
  }
  if (best.removed.empty()) return false;
  const double before = min_quality(w, best.removed);
  if (before <= 0.0 || best.quality <= std::max(before, 0.0) + kMinGain) return false;
  apply(w, best, stats);
  return true;
}

// Lowest SICN of `tets` (all holding node v) with v at x.
double star_quality(Work& w, int v, const std::vector<Tet>& tets, const Eigen::Vector3d& x) {
  const Eigen::Vector3d saved = w.V_.row(v);
  w.V_.row(v) = x;
  double q = std::numeric_limits<double>::infinity();
  for (const Tet& t : tets) q = std::min(q, w.sicn(t));
  w.V_.row(v) = saved;
  return q;
}

// Ascent of the lowest SICN of `tets` over the position x of node v (central-difference
// gradient of the worst tet, backtracking from 0.2 `length`); x, q updated. True if moved.
bool ascend(Work& w, int v, const std::vector<Tet>& tets, double length, int steps, Eigen::Vector3d& x, double& q) {
  const double h = 1e-4 * length;
  bool moved = false;
  const Eigen::Vector3d saved = w.V_.row(v);
  for (int step = 0; step < steps; ++step) {
    // Direction: the sum of the unit gradients of the tets within 0.02 of the lowest (a plain
    // worst-tet gradient stalls where two tets tie).
    w.V_.row(v) = x;
    std::vector<double> values;
    for (const Tet& t : tets) values.push_back(w.sicn(t));
    const double lowest = *std::min_element(values.begin(), values.end());
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < tets.size(); ++i) {
      if (values[i] > lowest + 0.02) continue;
      Eigen::Vector3d gi;
      for (int k = 0; k < 3; ++k) {
        w.V_(v, k) = x(k) + h;
        const double up = w.sicn(tets[i]);
        w.V_(v, k) = x(k) - h;
        const double down = w.sicn(tets[i]);
        w.V_(v, k) = x(k);
        gi(k) = (up - down) / (2 * h);
      }
      if (gi.norm() > 0.0) g += gi.normalized();
    }
    w.V_.row(v) = saved;
    if (!(g.norm() > 0.0)) break;
    g.normalize();
    bool improved = false;
    for (double alpha = 0.2 * length; alpha > 1e-3 * length; alpha *= 0.5) {
      const Eigen::Vector3d y = x + alpha * g;
      const double qy = star_quality(w, v, tets, y);
      if (qy > q + kMinGain) {
        x = y;
        q = qy;
        improved = moved = true;
        break;
      }
    }
    if (!improved) break;
  }
  w.V_.row(v) = saved;
  return moved;
}

// Mean distance from x to the other nodes of `tets`, and their centroid.
double star_length(const Work& w, int v, const std::vector<Tet>& tets, const Eigen::Vector3d& x,
                   Eigen::Vector3d& centroid) {
  centroid.setZero();
  double length = 0.0;
  int count = 0;
  for (const Tet& t : tets)
    for (int u : t)
      if (u != v) {
        centroid += w.V_.row(u).transpose();
        length += (w.V_.row(u).transpose() - x).norm();
        ++count;
      }
  centroid /= count;
  return length / count;
}

// Moves interior node v to raise the lowest SICN of its star: the star's centroid first, then
// ascent.
bool smooth_node(Work& w, int v, const TetImproveOptions& options) {
  if (w.fixed_[v] || w.node_tets_[v].empty()) return false;
  std::vector<Tet> star;
  for (int id : w.node_tets_[v]) star.push_back(w.tets_[id]);
  Eigen::Vector3d x = w.V_.row(v);
  double q = star_quality(w, v, star, x);
  if (q <= 0.0) return false;
  Eigen::Vector3d centroid;
  const double length = star_length(w, v, star, x, centroid);
  bool moved = false;
  const double qc = star_quality(w, v, star, centroid);
  if (qc > q + kMinGain) {
    x = centroid;
    q = qc;
    moved = true;
  }
  moved |= ascend(w, v, star, length, options.smoothing_steps, x, q);
  if (!moved) return false;
  w.V_.row(v) = x;
  for (int id : w.node_tets_[v]) {
    w.quality_[id] = w.sicn(w.tets_[id]);
    PELVIMESH_ASSERT(w.quality_[id] > 0.0);
  }
  return true;
}

// A cavity re-filled by the star of a new node at x over the cavity's boundary faces.
struct Insertion {
  std::vector<int> cavity;
  std::vector<Tet> star;
  Eigen::Vector3d x;
  double quality = -std::numeric_limits<double>::infinity();
};

// The best star of new node p (row p of V, already allocated) over `cavity`, from the best of
// `starts` then ascent.
Insertion fill_cavity(Work& w, int p, std::vector<int> cavity, const std::vector<Eigen::Vector3d>& starts,
                      const TetImproveOptions& options) {
  Insertion out;
  std::sort(cavity.begin(), cavity.end());
  cavity.erase(std::unique(cavity.begin(), cavity.end()), cavity.end());
  if (!one_region(w, cavity)) return out;
  for (int c : cavity) {
    const Tet& ct = w.tets_[c];
    for (int skip = 0; skip < 4; ++skip) {
      // Face opposite ct[skip] with the orientation that keeps (face, node) positive.
      static constexpr int kFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
      const std::array<int, 3> f{ct[kFace[skip][0]], ct[kFace[skip][1]], ct[kFace[skip][2]]};
      bool inner = false;
      for (int other : w.tets_with({f[0], f[1], f[2]}))
        inner = inner || (other != c && std::binary_search(cavity.begin(), cavity.end(), other));
      if (!inner) out.star.push_back({f[0], f[1], f[2], p});
    }
  }
  for (const Eigen::Vector3d& y : starts) {
    const double qy = star_quality(w, p, out.star, y);
    if (qy > out.quality) out.quality = qy, out.x = y;
  }
  if (out.quality > 0.0) {
    Eigen::Vector3d unused;
    const double length = star_length(w, p, out.star, out.x, unused);
    ascend(w, p, out.star, length, 4 * options.smoothing_steps, out.x, out.quality);
  }
  out.cavity = std::move(cavity);
  return out;
}

// Node insertion for a tet that flips and smoothing cannot fix (typically all four nodes on
// the surface): a cavity around it is replaced by the star of a new interior node p, p placed
// by ascent. Cavities tried: the tet with its neighbours across faces (p from between the
// tet's and the cavity's centroids), and the tets around each of its edges (an edge split, p
// from the edge's midpoint). The best is applied if it raises the cavity's lowest SICN.
bool insert_node(Work& w, int id, const TetImproveOptions& options, TetImproveStats& stats) {
  const Tet t = w.tets_[id];
  const int p = static_cast<int>(w.V_.rows());
  w.V_.conservativeResize(p + 1, 3);
  Eigen::Vector3d inner = Eigen::Vector3d::Zero();
  for (int v : t) inner += w.V_.row(v).transpose() / 4.0;

  std::vector<int> neighbours{id};
  for (int skip = 0; skip < 4; ++skip) {
    std::array<int, 3> f;
    int m = 0;
    for (int k = 0; k < 4; ++k)
      if (k != skip) f[m++] = t[k];
    for (int other : w.tets_with({f[0], f[1], f[2]})) neighbours.push_back(other);
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int c : neighbours)
    for (int v : w.tets_[c]) centroid += w.V_.row(v).transpose();
  centroid /= 4.0 * static_cast<double>(neighbours.size());
  std::vector<Eigen::Vector3d> starts;
  for (double s : {0.0, 0.25, 0.5, 0.75, 1.0}) starts.push_back(inner + s * (centroid - inner));
  Insertion best = fill_cavity(w, p, neighbours, starts, options);
  double best_gain = best.quality - (best.cavity.empty() ? 0.0 : min_quality(w, best.cavity));
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const Eigen::Vector3d mid = 0.5 * (w.V_.row(t[i]) + w.V_.row(t[j])).transpose();
      Insertion c = fill_cavity(w, p, w.tets_with({t[i], t[j]}), {mid, 0.5 * (mid + inner), inner}, options);
      if (c.cavity.empty()) continue;
      const double gain = c.quality - min_quality(w, c.cavity);
      if (gain > best_gain) best = std::move(c), best_gain = gain;
    }
  if (best.cavity.empty() || min_quality(w, best.cavity) <= 0.0 || best_gain <= kMinGain) {
    w.V_.conservativeResize(p, 3);
    return false;
  }
  w.V_.row(p) = best.x;
  w.node_tets_.emplace_back();
  w.fixed_.push_back(0);
  const int region = w.region_[id];
  for (int c : best.cavity) w.kill(c);
  for (const Tet& n : best.star) w.add(n, region);
  ++stats.nodes_inserted;
  return true;
}

// Live tets below the target, worst first (ties by index).
std::vector<int> poor_tets(const Work& w, double target) {
  std::vector<int> out;
  for (std::size_t id = 0; id < w.tets_.size(); ++id)
    if (w.alive_[id] && w.quality_[id] < target) out.push_back(static_cast<int>(id));
  std::sort(out.begin(), out.end(), [&](int a, int b) {
    return w.quality_[a] != w.quality_[b] ? w.quality_[a] < w.quality_[b] : a < b;
  });
  return out;
}

double live_min(const Work& w) {
  double q = std::numeric_limits<double>::infinity();
  for (std::size_t id = 0; id < w.tets_.size(); ++id)
    if (w.alive_[id]) q = std::min(q, w.quality_[id]);
  return q;
}

}  // namespace

TetImproveStats improve_tets(TetMesh& mesh, const TetImproveOptions& options) {
  TetImproveStats stats;
  if (mesh.T.rows() == 0) return stats;
  if (!mesh.region.empty() && mesh.region.size() != static_cast<std::size_t>(mesh.T.rows()))
    throw InputError("improve_tets: region must have one entry per tet");
  Work w(mesh);
  stats.sicn_min_before = live_min(w);
  for (int round = 0; round < options.rounds; ++round) {
    bool changed = false;
    for (int id : poor_tets(w, options.target_sicn))
      if (w.alive_[id] && w.quality_[id] < options.target_sicn) changed |= improve_by_flip(w, id, options, stats);
    if (options.insert_nodes)
      for (int id : poor_tets(w, options.insert_below))
        if (w.alive_[id] && w.quality_[id] < options.insert_below) changed |= insert_node(w, id, options, stats);
    std::vector<int> nodes;
    for (int id : poor_tets(w, options.target_sicn))
      for (int v : w.tets_[id])
        if (!w.fixed_[v]) nodes.push_back(v);
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    for (int v : nodes)
      if (smooth_node(w, v, options)) {
        ++stats.nodes_moved;
        changed = true;
      }
    ++stats.rounds;
    if (!changed) break;
  }
  stats.sicn_min_after = live_min(w);

  std::vector<int> keep;
  for (std::size_t id = 0; id < w.tets_.size(); ++id)
    if (w.alive_[id]) keep.push_back(static_cast<int>(id));
  mesh.T.resize(static_cast<Eigen::Index>(keep.size()), 4);
  mesh.region.assign(keep.size(), 0);
  for (std::size_t i = 0; i < keep.size(); ++i) {
    for (int k = 0; k < 4; ++k) mesh.T(static_cast<Eigen::Index>(i), k) = w.tets_[keep[i]][k];
    mesh.region[i] = w.region_[keep[i]];
  }
  return stats;
}

}  // namespace pm::tetra
