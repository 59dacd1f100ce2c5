#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "geometry/topology.h"

using namespace pm::geo;

TEST_CASE("icosphere: counts, unit radius, outward faces") {
  const int expected_v[] = {12, 42, 162, 642, 2562, 10242};
  for (int l = 0; l <= 5; ++l) {
    const Mesh m = icosphere(l);
    CHECK(m.V.rows() == expected_v[l]);
    CHECK(m.F.rows() == 20 * (1 << (2 * l)));
    CHECK((m.V.rowwise().norm().array() - 1.0).abs().maxCoeff() < 1e-14);
    const MatX3d N = face_normals(m);
    for (int f = 0; f < m.F.rows(); ++f) {
      const Eigen::RowVector3d c =
          (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))) / 3.0;
      CHECK(N.row(f).dot(c) > 0.0);
    }
  }
}

TEST_CASE("icosphere: area and volume converge to 4 pi and 4 pi / 3") {
  double last_area_error = 1e9, last_volume_error = 1e9;
  for (int l = 0; l <= 5; ++l) {
    const Mesh m = icosphere(l);
    const double area_error = 4.0 * std::numbers::pi - total_area(m);
    const double volume_error = 4.0 * std::numbers::pi / 3.0 - signed_volume(m);
    // Inscribed polyhedron: always below the sphere, and closer at every level.
    CHECK(area_error > 0.0);
    CHECK(volume_error > 0.0);
    CHECK(area_error < last_area_error);
    CHECK(volume_error < last_volume_error);
    last_area_error = area_error;
    last_volume_error = volume_error;
  }
  CHECK(last_area_error / (4.0 * std::numbers::pi) < 1e-3);
  CHECK(last_volume_error / (4.0 * std::numbers::pi / 3.0) < 2e-3);
}

TEST_CASE("icosphere_hierarchy: prefix vertices, parents, pooling") {
  const IcosphereHierarchy h = icosphere_hierarchy(4);
  REQUIRE(h.levels.size() == 5);
  REQUIRE(h.parents.size() == 4);
  REQUIRE(h.pool.size() == 4);
  for (int l = 0; l <= 4; ++l) {
    const Mesh m = icosphere(l);
    CHECK(m.V == h.levels[static_cast<size_t>(l)].V);
    CHECK(m.F == h.levels[static_cast<size_t>(l)].F);
  }
  for (size_t l = 0; l < 4; ++l) {
    const Mesh& coarse = h.levels[l];
    const Mesh& fine = h.levels[l + 1];
    const Eigen::Index nc = coarse.V.rows();
    CHECK(fine.V.topRows(nc) == coarse.V);
    REQUIRE(h.parents[l].size() == static_cast<size_t>(fine.V.rows()));
    const MatX2i coarse_edges = unique_edges(coarse.F);
    for (Eigen::Index v = 0; v < fine.V.rows(); ++v) {
      const auto [a, b] = h.parents[l][static_cast<size_t>(v)];
      if (v < nc) {
        CHECK(a == v);
        CHECK(b == v);
        continue;
      }
      CHECK(a < b);
      CHECK(b < nc);
      // The new vertex is the projected midpoint of a coarse edge.
      const Eigen::RowVector3d mid = (coarse.V.row(a) + coarse.V.row(b)).normalized();
      CHECK((fine.V.row(v) - mid).norm() < 1e-14);
      CHECK(coarse_edges(v - nc, 0) == a);
      CHECK(coarse_edges(v - nc, 1) == b);
    }
    REQUIRE(h.pool[l].size() == static_cast<size_t>(nc));
    const auto rings = vertex_neighbors(fine.F, static_cast<int>(fine.V.rows()));
    std::vector<int> covered(static_cast<size_t>(fine.V.rows()), 0);
    for (Eigen::Index c = 0; c < nc; ++c) {
      const auto& p = h.pool[l][static_cast<size_t>(c)];
      CHECK(p.front() == c);
      CHECK(p.size() == rings[static_cast<size_t>(c)].size() + 1);
      CHECK(p.size() == (c < 12 ? 6u : 7u));
      for (size_t i = 1; i < p.size(); ++i) {
        // A pooled fine vertex is a midpoint of an edge at c.
        const auto [a, b] = h.parents[l][static_cast<size_t>(p[i])];
        CHECK((a == c || b == c));
        ++covered[static_cast<size_t>(p[i])];
      }
    }
    // Every new fine vertex is pooled by exactly its two parents.
    for (Eigen::Index v = nc; v < fine.V.rows(); ++v) CHECK(covered[static_cast<size_t>(v)] == 2);
  }
}

TEST_CASE("icosphere: bad level throws InputError") {
  CHECK_THROWS_AS(icosphere(-1), pm::InputError);
  CHECK_THROWS_AS(icosphere(8), pm::InputError);
  CHECK_THROWS_AS(icosphere_hierarchy(8), pm::InputError);
  CHECK(icosphere_hierarchy(0).levels.size() == 1);
}
