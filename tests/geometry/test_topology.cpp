#include <doctest/doctest.h>

#include <algorithm>
#include <set>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/topology.h"

using namespace pm::geo;

namespace {

// Two triangles sharing edge (1, 2), plus a lone triangle and an unused vertex 7.
MatX3i small_faces() {
  MatX3i F(3, 3);
  F << 0, 1, 2, 2, 1, 3, 4, 5, 6;
  return F;
}

}  // namespace

TEST_CASE("unique_edges: sorted, a < b, equal to a naive set") {
  for (const MatX3i& F : {small_faces(), icosphere(2).F}) {
    std::set<std::pair<int, int>> naive;
    for (int f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = F(f, k), b = F(f, (k + 1) % 3);
        naive.insert({std::min(a, b), std::max(a, b)});
      }
    const MatX2i E = unique_edges(F);
    REQUIRE(E.rows() == static_cast<Eigen::Index>(naive.size()));
    Eigen::Index r = 0;
    for (const auto& [a, b] : naive) {
      CHECK(E(r, 0) == a);
      CHECK(E(r, 1) == b);
      ++r;
    }
  }
  // A closed triangle mesh has 3F/2 edges.
  const Mesh s = icosphere(3);
  CHECK(unique_edges(s.F).rows() * 2 == s.F.rows() * 3);
}

TEST_CASE("vertex_neighbors: sorted, symmetric, matches the faces") {
  const MatX3i F = small_faces();
  const auto nb = vertex_neighbors(F, 8);
  REQUIRE(nb.size() == 8);
  CHECK(nb[1] == std::vector<int>{0, 2, 3});
  CHECK(nb[3] == std::vector<int>{1, 2});
  CHECK(nb[7].empty());
  const Mesh s = icosphere(2);
  const auto ring = vertex_neighbors(s.F, static_cast<int>(s.V.rows()));
  for (size_t i = 0; i < ring.size(); ++i) {
    CHECK(std::is_sorted(ring[i].begin(), ring[i].end()));
    // Icosphere valences are 5 (the 12 original vertices) or 6.
    CHECK(ring[i].size() == (i < 12 ? 5u : 6u));
    for (int j : ring[i]) {
      const auto& back = ring[static_cast<size_t>(j)];
      CHECK(std::binary_search(back.begin(), back.end(), static_cast<int>(i)));
    }
  }
  CHECK_THROWS_AS(vertex_neighbors(F, 5), pm::InputError);
  CHECK_THROWS_AS(vertex_neighbors(F, -1), pm::InputError);
}

TEST_CASE("vertex_faces: sorted lists of faces holding the vertex") {
  const Mesh s = icosphere(2);
  const auto vf = vertex_faces(s.F, static_cast<int>(s.V.rows()));
  size_t total = 0;
  for (size_t v = 0; v < vf.size(); ++v) {
    CHECK(std::is_sorted(vf[v].begin(), vf[v].end()));
    for (int f : vf[v]) CHECK((s.F.row(f).array() == static_cast<int>(v)).any());
    total += vf[v].size();
  }
  CHECK(total == static_cast<size_t>(3 * s.F.rows()));
  MatX3i bad(1, 3);
  bad << 0, 1, -1;
  CHECK_THROWS_AS(vertex_faces(bad, 3), pm::InputError);
}

TEST_CASE("face_adjacency: the face across each edge holds that edge, and points back") {
  const Mesh s = icosphere(2);
  const MatX3i A = face_adjacency(s.F);
  for (int f = 0; f < s.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int g = A(f, k);
      REQUIRE(g >= 0);
      CHECK(g != f);
      const int a = s.F(f, k), b = s.F(f, (k + 1) % 3);
      CHECK((s.F.row(g).array() == a).any());
      CHECK((s.F.row(g).array() == b).any());
      CHECK((A.row(g).array() == f).any());
    }
  }
  const MatX3i B = face_adjacency(small_faces());
  CHECK(B(0, 1) == 1);  // edge 1 -> 2 of face 0
  CHECK(B(1, 0) == 0);  // edge 2 -> 1 of face 1
  CHECK(B(0, 0) == -1);
  CHECK((B.row(2).array() == -1).all());
}

TEST_CASE("face_components: labelled by lowest face") {
  const MatX3i F = small_faces();
  CHECK(face_components(F) == std::vector<int>{0, 0, 1});
  // Lone triangle first: its label comes first.
  MatX3i G(3, 3);
  G << 4, 5, 6, 0, 1, 2, 2, 1, 3;
  CHECK(face_components(G) == std::vector<int>{0, 1, 1});
  const Mesh s = icosphere(3);
  const auto c = face_components(s.F);
  CHECK(std::all_of(c.begin(), c.end(), [](int x) { return x == 0; }));
  CHECK(face_components(MatX3i(0, 3)).empty());
}
