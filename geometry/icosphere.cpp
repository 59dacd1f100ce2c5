#include "geometry/icosphere.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

void check_level(int level, const char* who) {
  if (level < 0 || level > kMaxIcosphereLevel) {
    throw InputError(std::string(who) + ": level must be in 0.." +
                     std::to_string(kMaxIcosphereLevel) + ", got " + std::to_string(level));
  }
}

// The 12 vertices (0, +-1, +-phi) and cyclic permutations; the 20 faces are the triples whose
// vertices are pairwise at the edge length 2, oriented so the normal points away from 0.
Mesh icosahedron() {
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  Mesh m;
  m.V.resize(12, 3);
  int r = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (double s1 : {-1.0, 1.0}) {
      for (double s2 : {-1.0, 1.0}) {
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        p((axis + 1) % 3) = s1;
        p((axis + 2) % 3) = s2 * phi;
        m.V.row(r++) = p.transpose();
      }
    }
  }
  auto is_edge = [&](int a, int b) {
    return std::abs((m.V.row(a) - m.V.row(b)).squaredNorm() - 4.0) < 1e-9;
  };
  std::vector<std::array<int, 3>> faces;
  for (int a = 0; a < 12; ++a) {
    for (int b = a + 1; b < 12; ++b) {
      for (int c = b + 1; c < 12; ++c) {
        if (!is_edge(a, b) || !is_edge(b, c) || !is_edge(a, c)) continue;
        const Eigen::Vector3d pa = m.V.row(a), pb = m.V.row(b), pc = m.V.row(c);
        if ((pb - pa).cross(pc - pa).dot(pa) > 0)
          faces.push_back({a, b, c});
        else
          faces.push_back({a, c, b});
      }
    }
  }
  PELVIMESH_ASSERT(faces.size() == 20);
  m.F.resize(20, 3);
  for (int f = 0; f < 20; ++f) {
    for (int k = 0; k < 3; ++k) m.F(f, k) = faces[static_cast<size_t>(f)][static_cast<size_t>(k)];
  }
  m.V.rowwise().normalize();
  return m;
}

struct Subdivision {
  Mesh fine;
  std::vector<std::array<int, 2>> parents;
};

// One 1-to-4 split. Edge e of unique_edges(coarse.F) becomes fine vertex #V + e.
Subdivision subdivide(const Mesh& coarse) {
  const Eigen::Index nv = coarse.V.rows();
  const MatX2i E = unique_edges(coarse.F);
  Subdivision s;
  s.fine.V.resize(nv + E.rows(), 3);
  s.fine.V.topRows(nv) = coarse.V;
  s.parents.resize(static_cast<size_t>(nv + E.rows()));
  for (Eigen::Index v = 0; v < nv; ++v) s.parents[static_cast<size_t>(v)] = {int(v), int(v)};
  for (Eigen::Index e = 0; e < E.rows(); ++e) {
    s.fine.V.row(nv + e) = (coarse.V.row(E(e, 0)) + coarse.V.row(E(e, 1))).normalized();
    s.parents[static_cast<size_t>(nv + e)] = {E(e, 0), E(e, 1)};
  }
  auto midpoint = [&](int a, int b) {
    const std::array<int, 2> key{std::min(a, b), std::max(a, b)};
    // E is sorted lexicographically: binary search over its rows.
    Eigen::Index lo = 0, hi = E.rows();
    while (lo < hi) {
      const Eigen::Index mid = (lo + hi) / 2;
      const std::array<int, 2> row{E(mid, 0), E(mid, 1)};
      if (row < key)
        lo = mid + 1;
      else
        hi = mid;
    }
    PELVIMESH_ASSERT(lo < E.rows() && E(lo, 0) == key[0] && E(lo, 1) == key[1]);
    return static_cast<int>(nv + lo);
  };
  s.fine.F.resize(coarse.F.rows() * 4, 3);
  for (Eigen::Index f = 0; f < coarse.F.rows(); ++f) {
    const int a = coarse.F(f, 0), b = coarse.F(f, 1), c = coarse.F(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    s.fine.F.row(4 * f + 0) << a, ab, ca;
    s.fine.F.row(4 * f + 1) << ab, b, bc;
    s.fine.F.row(4 * f + 2) << ca, bc, c;
    s.fine.F.row(4 * f + 3) << ab, bc, ca;
  }
  return s;
}

}  // namespace

IcosphereHierarchy icosphere_hierarchy(int max_level) {
  check_level(max_level, "icosphere_hierarchy");
  IcosphereHierarchy h;
  h.levels.push_back(icosahedron());
  for (int l = 0; l < max_level; ++l) {
    Subdivision s = subdivide(h.levels.back());
    const auto& coarse = h.levels.back();
    const int nv_coarse = static_cast<int>(coarse.V.rows());
    const auto rings = vertex_neighbors(s.fine.F, static_cast<int>(s.fine.V.rows()));
    std::vector<std::vector<int>> pool(static_cast<size_t>(nv_coarse));
    for (int c = 0; c < nv_coarse; ++c) {
      auto& list = pool[static_cast<size_t>(c)];
      list.push_back(c);
      list.insert(list.end(), rings[static_cast<size_t>(c)].begin(),
                  rings[static_cast<size_t>(c)].end());
      std::sort(list.begin(), list.end());
    }
    h.parents.push_back(std::move(s.parents));
    h.pool.push_back(std::move(pool));
    h.levels.push_back(std::move(s.fine));
  }
  return h;
}

Mesh icosphere(int level) {
  check_level(level, "icosphere");
  Mesh m = icosahedron();
  for (int l = 0; l < level; ++l) m = subdivide(m).fine;
  return m;
}

}  // namespace pm::geo
