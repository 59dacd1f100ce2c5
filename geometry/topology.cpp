#include "geometry/topology.h"

#include <algorithm>
#include <array>
#include <numeric>
#include <string>
#include <tuple>

#include "common/error.h"

namespace pm::geo {

namespace {

// Directed half-edges (min, max, face, k), sorted by (min, max, face, k): faces sharing an
// undirected edge become adjacent rows.
struct HalfEdge {
  int a, b, face, k;
  bool operator<(const HalfEdge& o) const {
    return std::tie(a, b, face, k) < std::tie(o.a, o.b, o.face, o.k);
  }
};

std::vector<HalfEdge> sorted_half_edges(const MatX3i& F) {
  std::vector<HalfEdge> h;
  h.reserve(static_cast<size_t>(F.rows()) * 3);
  for (int f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int u = F(f, k), v = F(f, (k + 1) % 3);
      h.push_back({std::min(u, v), std::max(u, v), f, k});
    }
  }
  std::sort(h.begin(), h.end());
  return h;
}

void check_indices(const MatX3i& F, int num_vertices, const char* who) {
  if (num_vertices < 0) throw InputError(std::string(who) + ": num_vertices must be >= 0");
  if (F.size() == 0) return;
  if (F.minCoeff() < 0 || F.maxCoeff() >= num_vertices) {
    throw InputError(std::string(who) + ": face index outside [0, num_vertices)");
  }
}

}  // namespace

MatX2i unique_edges(const MatX3i& F) {
  std::vector<std::array<int, 2>> e;
  e.reserve(static_cast<size_t>(F.rows()) * 3);
  for (int f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int u = F(f, k), v = F(f, (k + 1) % 3);
      if (u == v) continue;  // a degenerate face contributes no edge of zero length
      e.push_back({std::min(u, v), std::max(u, v)});
    }
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  MatX2i E(static_cast<Eigen::Index>(e.size()), 2);
  for (size_t i = 0; i < e.size(); ++i) {
    E(static_cast<Eigen::Index>(i), 0) = e[i][0];
    E(static_cast<Eigen::Index>(i), 1) = e[i][1];
  }
  return E;
}

std::vector<std::vector<int>> vertex_neighbors(const MatX3i& F, int num_vertices) {
  check_indices(F, num_vertices, "vertex_neighbors");
  std::vector<std::vector<int>> nb(static_cast<size_t>(num_vertices));
  const MatX2i E = unique_edges(F);
  // Each edge once in both directions, then sort every list (a vertex's list gets its
  // higher neighbours and its lower ones interleaved otherwise).
  for (Eigen::Index i = 0; i < E.rows(); ++i) {
    nb[static_cast<size_t>(E(i, 0))].push_back(E(i, 1));
    nb[static_cast<size_t>(E(i, 1))].push_back(E(i, 0));
  }
  for (auto& list : nb) std::sort(list.begin(), list.end());
  return nb;
}

std::vector<std::vector<int>> vertex_faces(const MatX3i& F, int num_vertices) {
  check_indices(F, num_vertices, "vertex_faces");
  std::vector<std::vector<int>> vf(static_cast<size_t>(num_vertices));
  for (int f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      auto& list = vf[static_cast<size_t>(F(f, k))];
      if (list.empty() || list.back() != f) list.push_back(f);  // repeated index in one face
    }
  }
  return vf;  // faces visited in ascending order: already sorted
}

MatX3i face_adjacency(const MatX3i& F) {
  MatX3i A = MatX3i::Constant(F.rows(), 3, -1);
  const std::vector<HalfEdge> h = sorted_half_edges(F);
  size_t i = 0;
  while (i < h.size()) {
    size_t j = i;
    while (j < h.size() && h[j].a == h[i].a && h[j].b == h[i].b) ++j;
    // Rows [i, j) share one undirected edge; each takes the first other face of the group.
    for (size_t r = i; r < j; ++r) {
      if (h[r].a == h[r].b) continue;
      for (size_t s = i; s < j; ++s) {
        if (h[s].face != h[r].face) {
          A(h[r].face, h[r].k) = h[s].face;
          break;
        }
      }
    }
    i = j;
  }
  return A;
}

std::vector<int> face_components(const MatX3i& F) {
  const int nf = static_cast<int>(F.rows());
  std::vector<int> parent(static_cast<size_t>(nf));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<size_t>(x)] != x) {
      parent[static_cast<size_t>(x)] = parent[static_cast<size_t>(parent[static_cast<size_t>(x)])];
      x = parent[static_cast<size_t>(x)];
    }
    return x;
  };
  const std::vector<HalfEdge> h = sorted_half_edges(F);
  for (size_t i = 1; i < h.size(); ++i) {
    if (h[i].a != h[i - 1].a || h[i].b != h[i - 1].b || h[i].a == h[i].b) continue;
    const int ra = find(h[i].face), rb = find(h[i - 1].face);
    if (ra != rb) parent[static_cast<size_t>(std::max(ra, rb))] = std::min(ra, rb);
  }
  // Roots are the smallest face of their set, so scanning faces in order numbers them.
  std::vector<int> label(static_cast<size_t>(nf), -1);
  int count = 0;
  for (int f = 0; f < nf; ++f) {
    const int r = find(f);
    if (label[static_cast<size_t>(r)] < 0) label[static_cast<size_t>(r)] = count++;
    label[static_cast<size_t>(f)] = label[static_cast<size_t>(r)];
  }
  return label;
}

}  // namespace pm::geo
