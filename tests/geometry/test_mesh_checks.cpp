#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_checks.h"
#include "geometry/topology.h"

using namespace pm::geo;

namespace {

Mesh cube() {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1), ((i >> 1) & 1), ((i >> 2) & 1);
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
      1, 3, 5, 3, 7, 5;
  return m;
}

// Torus, major radius R, minor r, n x m quads split in two; outward.
Mesh torus(int n, int m, double R, double r) {
  Mesh t;
  t.V.resize(n * m, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * std::numbers::pi * i / n, v = 2 * std::numbers::pi * j / m;
      t.V.row(i * m + j) << (R + r * std::cos(v)) * std::cos(u),
          (R + r * std::cos(v)) * std::sin(u), r * std::sin(v);
    }
  t.F.resize(2 * n * m, 3);
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m,
                d = i * m + (j + 1) % m;
      t.F.row(f++) << a, b, c;
      t.F.row(f++) << a, c, d;
    }
  return t;
}

Mesh merged(const Mesh& a, const Mesh& b, const Eigen::RowVector3d& shift) {
  Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, (b.V.rowwise() + shift);
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

}  // namespace

TEST_CASE("check_mesh: icospheres and a cube are FE-ready, genus 0") {
  for (int l = 0; l <= 4; ++l) {
    const MeshReport r = check_mesh(icosphere(l));
    CHECK(r.fe_ready());
    CHECK(r.euler_characteristic == 2);
    CHECK(r.genus == 0);
    CHECK(r.num_edges * 2 == r.num_faces * 3);
  }
  const MeshReport c = check_mesh(cube());
  CHECK(c.fe_ready());
  CHECK(c.genus == 0);
  CHECK(c.signed_volume == doctest::Approx(1.0));
  CHECK(c.summary().find("FE-ready") != std::string::npos);
  CHECK(c.summary().find("not FE-ready") == std::string::npos);
}

TEST_CASE("check_mesh: a torus has genus 1") {
  const Mesh t = torus(24, 12, 2.0, 0.7);
  const MeshReport r = check_mesh(t);
  CHECK(r.boundary_edges == 0);
  CHECK(r.non_manifold_edges == 0);
  CHECK(r.non_manifold_vertices == 0);
  CHECK(r.euler_characteristic == 0);
  CHECK(r.genus == 1);
  CHECK(r.consistently_oriented);
  CHECK(r.self_intersections.empty());
  CHECK(!r.fe_ready());
  CHECK(r.summary().find("not FE-ready") != std::string::npos);
}

TEST_CASE("check_mesh: components, boundaries, orientation") {
  const Mesh two = merged(icosphere(1), torus(16, 8, 1.0, 0.3), {5, 0, 0});
  const MeshReport r2 = check_mesh(two);
  CHECK(r2.components == 2);
  CHECK(r2.component_genus == std::vector<int>{0, 1});
  CHECK(r2.genus == 1);
  CHECK(!r2.fe_ready());

  Mesh open = icosphere(2);
  open.F = open.F.topRows(open.F.rows() - 1).eval();
  const MeshReport ro = check_mesh(open);
  CHECK(ro.boundary_edges == 3);
  CHECK(ro.genus == -1);
  CHECK(!ro.fe_ready());

  Mesh flipped = icosphere(2);
  std::swap(flipped.F(7, 1), flipped.F(7, 2));
  const MeshReport rf = check_mesh(flipped);
  CHECK(!rf.consistently_oriented);
  CHECK(!rf.fe_ready());

  Mesh reversed = icosphere(2);
  reversed.F.col(1).swap(reversed.F.col(2));
  const MeshReport rr = check_mesh(reversed);
  CHECK(rr.consistently_oriented);
  CHECK(!rr.outward);
  CHECK(!rr.fe_ready());
}

TEST_CASE("check_mesh: non-manifold edges and vertices") {
  // Three triangles on one edge (0, 1).
  Mesh fin;
  fin.V.resize(5, 3);
  fin.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  fin.F.resize(3, 3);
  fin.F << 0, 1, 2, 1, 0, 3, 0, 1, 4;
  const MeshReport rf = check_mesh(fin);
  CHECK(rf.non_manifold_edges == 1);
  CHECK(rf.boundary_edges == 6);
  // Two cubes touching at one corner (cube vertex 7 = second cube's vertex 0): a bowtie vertex.
  Mesh a = cube(), b = cube();
  Mesh bow = merged(a, b, {1, 1, 1});
  for (Eigen::Index i = 0; i < bow.F.size(); ++i) {
    if (bow.F.data()[i] == 8) bow.F.data()[i] = 7;
  }
  const MeshReport rb = check_mesh(bow);
  CHECK(rb.non_manifold_vertices == 1);
  CHECK(rb.non_manifold_edges == 0);
  CHECK(rb.unreferenced_vertices == 1);  // the old second-cube corner
  CHECK(rb.components == 2);
  CHECK(!rb.fe_ready());
}

TEST_CASE("check_mesh: degenerate and duplicate faces, unreferenced vertices") {
  Mesh m = icosphere(2);
  const Eigen::Index nf = m.F.rows(), nv = m.V.rows();
  m.V.conservativeResize(nv + 2, 3);
  m.V.row(nv) = (m.V.row(0) + m.V.row(1)) / 2;  // on a chord: collinear with 0 and 1
  m.V.row(nv + 1) << 9, 9, 9;                   // unused
  m.F.conservativeResize(nf + 3, 3);
  m.F.row(nf) << 0, 0, 5;                         // repeated index
  m.F.row(nf + 1) << 0, static_cast<int>(nv), 1;  // zero area
  m.F.row(nf + 2) = m.F.row(3).reverse();         // duplicate, opposite orientation
  const MeshReport r = check_mesh(m);
  CHECK(r.degenerate_faces == 2);
  CHECK(r.duplicate_faces == 1);
  CHECK(r.unreferenced_vertices == 1);
  CHECK(!r.fe_ready());
  CHECK(degenerate_faces(m, 1e-10) == std::vector<int>{int(nf), int(nf + 1)});
  CHECK(duplicate_faces(m.F) == std::vector<int>{int(nf + 2)});
  // A generous relative threshold flags the normal faces too.
  CHECK(degenerate_faces(icosphere(1), 10.0).size() == 80u);
  CHECK_THROWS_AS(degenerate_faces(m, -1.0), pm::InputError);
}

TEST_CASE("check_mesh: a vertex pushed through the sphere self-intersects") {
  Mesh m = icosphere(3);
  m.V.row(0) *= -1.5;
  const MeshReport r = check_mesh(m);
  CHECK(!r.self_intersections.empty());
  CHECK(!r.fe_ready());
  Mesh bad = icosphere(1);
  bad.F(0, 0) = -1;
  CHECK_THROWS_AS(check_mesh(bad), pm::InputError);
}

TEST_CASE("check_mesh: on random face soups, the same components, degenerate faces and vertex counts as the separate functions") {
  // check_mesh computes components, the mean edge length and each vertex's faces from its own
  // edge list; they must agree with face_components, degenerate_faces and vertex_faces.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int nv = 3 + static_cast<int>(rng() % 12), nf = 1 + static_cast<int>(rng() % 25);
    Mesh m;
    m.V.resize(nv, 3);
    for (int v = 0; v < nv; ++v)
      for (int a = 0; a < 3; ++a) m.V(v, a) = static_cast<double>(rng() % 5);  // coincident points too
    m.F.resize(nf, 3);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) m.F(f, k) = static_cast<int>(rng() % static_cast<unsigned>(nv));  // repeats too
    const MeshReport r = check_mesh(m, {.find_self_intersections = false});
    const std::vector<int> comp = face_components(m.F);
    CHECK(r.components == *std::max_element(comp.begin(), comp.end()) + 1);
    CHECK(r.degenerate_faces == static_cast<int>(degenerate_faces(m, 1e-10).size()));
    const auto vf = vertex_faces(m.F, nv);
    int unreferenced = 0;
    for (const auto& faces : vf) unreferenced += faces.empty();
    CHECK(r.unreferenced_vertices == unreferenced);
    CHECK(r.euler_characteristic == (nv - unreferenced) - r.num_edges + nf);
  }
}
