#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_repair.h"
#include "geometry/io/mesh_io.h"
#include "geometry/self_intersection.h"
#include "tests/support/shared_data.h"

using namespace pm::geo;
using Vec3 = Eigen::Vector3d;

namespace {


std::vector<std::array<int, 2>> naive_self_intersections(const Mesh& m) {
  std::vector<std::array<int, 2>> out;
  for (int f = 0; f < m.F.rows(); ++f)
    for (int g = f + 1; g < m.F.rows(); ++g)
      if (faces_intersect(m, f, g)) out.push_back({f, g});
  return out;
}

Mesh two_triangles(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& e,
                   const Vec3& f, const std::array<int, 6>& idx, int nv) {
  Mesh m;
  m.V.resize(nv, 3);
  const Vec3* p[6] = {&a, &b, &c, &d, &e, &f};
  for (int i = 0; i < 6; ++i) m.V.row(idx[static_cast<size_t>(i)]) = p[i]->transpose();
  m.F.resize(2, 3);
  m.F << idx[0], idx[1], idx[2], idx[3], idx[4], idx[5];
  return m;
}

// Independent reference: the separating axis theorem. Two closed triangles are disjoint iff
// their projections on some axis are disjoint; the axes to try are both normals, the 9 edge
// cross products and (for coplanar pairs) the in-plane edge normals.
bool sat_intersect(const std::array<Vec3, 3>& p, const std::array<Vec3, 3>& q) {
  const Vec3 np = (p[1] - p[0]).cross(p[2] - p[0]), nq = (q[1] - q[0]).cross(q[2] - q[0]);
  std::vector<Vec3> axes{np, nq};
  for (int i = 0; i < 3; ++i) {
    const Vec3 ep = p[(i + 1) % 3] - p[i], eq = q[(i + 1) % 3] - q[i];
    axes.push_back(np.cross(ep));
    axes.push_back(nq.cross(eq));
    for (int j = 0; j < 3; ++j) axes.push_back(ep.cross(q[(j + 1) % 3] - q[j]));
  }
  for (const Vec3& axis : axes) {
    if (axis.norm() < 1e-12) continue;
    double plo = 1e300, phi = -1e300, qlo = 1e300, qhi = -1e300;
    for (int k = 0; k < 3; ++k) {
      plo = std::min(plo, axis.dot(p[k]));
      phi = std::max(phi, axis.dot(p[k]));
      qlo = std::min(qlo, axis.dot(q[k]));
      qhi = std::max(qhi, axis.dot(q[k]));
    }
    if (phi < qlo || qhi < plo) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("triangles_intersect: agrees with the separating axis theorem on random pairs") {
  pm::Rng rng(11);
  int hits = 0, coplanar_hits = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const bool coplanar = trial % 2 == 1;
    std::array<Vec3, 3> p, q;
    for (auto* t : {&p, &q})
      for (Vec3& x : *t) x = Vec3(rng.uniform(), rng.uniform(), coplanar ? 0.25 : rng.uniform());
    const bool expected = sat_intersect(p, q);
    CHECK(triangles_intersect(p[0], p[1], p[2], q[0], q[1], q[2]) == expected);
    CHECK(triangles_intersect(q[0], q[2], q[1], p[1], p[0], p[2]) == expected);  // order-free
    (coplanar ? coplanar_hits : hits) += expected;
  }
  // Both outcomes occur often in both families, so the comparison is not vacuous.
  CHECK(hits > 300);
  CHECK(hits < 1700);
  CHECK(coplanar_hits > 300);
  CHECK(coplanar_hits < 1700);
}

TEST_CASE("triangles_intersect: basic configurations") {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Piercing through the interior.
  CHECK(triangles_intersect(a, b, c, {0.2, 0.2, -1}, {0.3, 0.2, 1}, {0.2, 0.4, 1}));
  // Above the plane.
  CHECK(!triangles_intersect(a, b, c, {0, 0, 0.1}, {1, 0, 0.2}, {0, 1, 0.3}));
  // Crossing the plane but outside the triangle.
  CHECK(!triangles_intersect(a, b, c, {2, 2, -1}, {3, 2, 1}, {2, 3, 1}));
  // Coplanar overlapping, coplanar contained, coplanar disjoint.
  CHECK(triangles_intersect(a, b, c, {0.5, 0.5, 0}, {-0.5, 0.5, 0}, {0.5, -0.5, 0}));
  CHECK(triangles_intersect(a, b, c, {0.1, 0.1, 0}, {0.2, 0.1, 0}, {0.1, 0.2, 0}));
  CHECK(!triangles_intersect(a, b, c, {1, 1, 0}, {2, 1, 0}, {1, 2, 0}));
  // Touching: a vertex on the face counts as contact.
  CHECK(triangles_intersect(a, b, c, {0.2, 0.2, 0}, {0.3, 0.2, 1}, {0.2, 0.4, 1}));
  // Degenerate triangle: never.
  CHECK(!triangles_intersect(a, b, {2, 0, 0}, {0.2, 0.2, -1}, {0.3, 0.2, 1}, {0.2, 0.4, 1}));
}

TEST_CASE("faces_intersect: the shared-vertex and shared-edge rules") {
  const Vec3 s(0, 0, 0);
  // Share vertex 0 only, fan neighbours that do not overlap: no intersection.
  Mesh fan =
      two_triangles(s, {1, 0, 0}, {0, 1, 0}, s, {-1, 0, 0}, {0, -1, 0}, {0, 1, 2, 0, 3, 4}, 5);
  CHECK(!faces_intersect(fan, 0, 1));
  // Share vertex 0 and cross elsewhere: face 1 passes through face 0's interior.
  Mesh cross = two_triangles(s, {1, 0, 0}, {0, 1, 0}, s, {0.5, 0.4, -1}, {0.4, 0.5, 1},
                             {0, 1, 2, 0, 3, 4}, 5);
  CHECK(faces_intersect(cross, 0, 1));
  // Share vertex 0, coplanar, wedges overlap.
  Mesh fold_v =
      two_triangles(s, {1, 0, 0}, {0, 1, 0}, s, {1, 0.5, 0}, {0.5, 1, 0}, {0, 1, 2, 0, 3, 4}, 5);
  CHECK(faces_intersect(fold_v, 0, 1));
  // Share an edge, bent: no intersection. Folded flat onto each other: intersection.
  Mesh bent = two_triangles({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {0.3, -1, 0.5},
                            {0, 1, 2, 1, 0, 3}, 4);
  CHECK(!faces_intersect(bent, 0, 1));
  Mesh folded = two_triangles({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {0.3, 0.5, 0},
                              {0, 1, 2, 1, 0, 3}, 4);
  CHECK(faces_intersect(folded, 0, 1));
  Mesh flat = two_triangles({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {0.3, -0.5, 0},
                            {0, 1, 2, 1, 0, 3}, 4);
  CHECK(!faces_intersect(flat, 0, 1));
  CHECK_THROWS_AS(faces_intersect(flat, 0, 0), pm::InputError);
  CHECK_THROWS_AS(faces_intersect(flat, 0, 2), pm::InputError);
}

TEST_CASE("self_intersections: equal to the naive O(F^2) loop on random meshes") {
  pm::Rng rng(42);
  size_t total = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Mesh m;
    const int nv = 12 + trial, nf = 40;
    m.V.resize(nv, 3);
    for (int v = 0; v < nv; ++v) m.V.row(v) << rng.uniform(), rng.uniform(), rng.uniform();
    m.F.resize(nf, 3);
    for (int f = 0; f < nf; ++f) {
      int a = int(rng.below(nv)), b = int(rng.below(nv)), c = int(rng.below(nv));
      while (b == a) b = int(rng.below(nv));
      while (c == a || c == b) c = int(rng.below(nv));
      m.F.row(f) << a, b, c;
    }
    const auto fast = self_intersections(m);
    CHECK(fast == naive_self_intersections(m));
    total += fast.size();
  }
  CHECK(total > 20);  // the comparison is not vacuous
  // A crumpled sphere: local intersections, many between faces sharing vertices. (Radial noise
  // alone would not do: a star-shaped surface cannot self-intersect.)
  Mesh s = icosphere(2);
  for (Eigen::Index v = 0; v < s.V.rows(); ++v) {
    s.V.row(v) += 0.15 * Eigen::RowVector3d(rng.normal(), rng.normal(), rng.normal());
  }
  const auto fast = self_intersections(s);
  CHECK(!fast.empty());
  CHECK(fast == naive_self_intersections(s));
}

TEST_CASE("self_intersections: none on icospheres; a vertex pushed through the far side") {
  for (int l = 0; l <= 5; ++l) CHECK(self_intersections(icosphere(l)).empty());
  Mesh m = icosphere(3);
  m.V.row(0) *= -1.5;  // vertex 0 goes through the opposite side and out
  const auto fast = self_intersections(m);
  CHECK(!fast.empty());
  CHECK(fast == naive_self_intersections(m));
  // Every reported pair involves a face of vertex 0 (nothing else moved).
  for (const auto& [f, g] : fast) {
    CHECK(((m.F.row(f).array() == 0).any() || (m.F.row(g).array() == 0).any()));
  }
}

TEST_CASE("self_intersections: the real organ meshes are clean" * pm::test::needs_shared_data()) {
  for (const char* name :
       {"hra_male_bladder.stl", "hra_female_uterus.stl", "hra_male_rectum.stl"}) {
    const Mesh m =
        read_mesh(pm::test::shared_data(std::string("real/meshes/") + name));
    INFO(name);
    CHECK(m.F.rows() > 1000);
    CHECK(self_intersections(m).empty());
  }
}

TEST_CASE("self_intersections: 1 thread and all threads agree; timing on 20480 faces") {
  Mesh m = icosphere(5);
  pm::Rng rng(3);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) *= 1.0 + 0.004 * rng.normal();
  m.V.row(0) *= -1.5;
  const auto all = self_intersections(m);
  std::vector<std::array<int, 2>> one;
  double best_ms = 1e9;
  {
    pm::ThreadLimit limit(1);
    for (int rep = 0; rep < 5; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      one = self_intersections(m);
      const auto t1 = std::chrono::steady_clock::now();
      best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
  }
  CHECK(one == all);
  CHECK(!all.empty());
  MESSAGE("self_intersections, icosphere level 5 (20480 faces), 1 thread: " << best_ms << " ms");
  Mesh bad = m;
  bad.F(5, 1) = -2;
  CHECK_THROWS_AS(self_intersections(bad), pm::InputError);
}

TEST_CASE("self_intersections: empty and degenerate-only meshes give no pairs") {
  CHECK(self_intersections(Mesh{}).empty());
  Mesh m;
  m.V.resize(3, 3);
  m.V << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  m.F.resize(3, 3);
  m.F << 0, 1, 2, 0, 0, 1, 2, 1, 0;  // collinear, repeated index, collinear again
  CHECK(self_intersections(m).empty());
}
