#include <doctest/doctest.h>

#include "geometry/icosphere.h"
#include "geometry/mesh_checks.h"
#include "geometry/self_intersection.h"
#include "geometry/surface_contacts.h"

using namespace pm;
using geo::Mesh;

namespace {

Mesh ball(int level, double radius, const Eigen::RowVector3d& centre) {
  Mesh m = geo::icosphere(level);
  m.V = (m.V * radius).rowwise() + centre;
  return m;
}

}  // namespace

TEST_CASE("surface contact: crossing pairs match a naive loop over all face pairs") {
  const Mesh a = ball(2, 10, {0, 0, 0}), b = ball(2, 10, {17, 3, 1});  // overlapping by ~2.7 mm
  const geo::SurfaceContact c = geo::surface_contact(a, b);
  std::vector<std::array<int, 2>> naive;
  for (Eigen::Index f = 0; f < a.F.rows(); ++f)
    for (Eigen::Index g = 0; g < b.F.rows(); ++g)
      if (geo::triangles_intersect(a.V.row(a.F(f, 0)), a.V.row(a.F(f, 1)), a.V.row(a.F(f, 2)), b.V.row(b.F(g, 0)),
                                   b.V.row(b.F(g, 1)), b.V.row(b.F(g, 2))))
        naive.push_back({static_cast<int>(f), static_cast<int>(g)});
  CHECK(!naive.empty());
  CHECK(c.crossing == naive);
  CHECK_FALSE(c.a_inside_b);
  CHECK(c.touching());
}

TEST_CASE("surface contact: apart, and one inside the other") {
  const Mesh a = ball(2, 10, {0, 0, 0});
  CHECK_FALSE(geo::surface_contact(a, ball(2, 10, {25, 0, 0})).touching());
  const geo::SurfaceContact nested = geo::surface_contact(ball(2, 3, {1, 0, 0}), a);
  CHECK(nested.crossing.empty());
  CHECK(nested.a_inside_b);
  CHECK_FALSE(nested.b_inside_a);
}

TEST_CASE("separate_surfaces pulls two overlapping balls apart locally and keeps them FE-ready") {
  Mesh a = ball(3, 10, {0, 0, 0}), b = ball(3, 10, {19.2, 0, 0});  // 0.8 mm overlap
  const Mesh a0 = a, b0 = b;
  const geo::SeparationResult r = geo::separate_surfaces(a, b);
  CHECK(r.crossing_before > 0);
  CHECK(r.crossing_after == 0);
  CHECK_FALSE(geo::surface_contact(a, b).touching());
  CHECK(geo::check_mesh(a).fe_ready());
  CHECK(geo::check_mesh(b).fe_ready());
  CHECK(r.max_move_mm < 3.0);
  // Only the contact moved: vertices far from it are where they were.
  for (Eigen::Index v = 0; v < a.V.rows(); ++v)
    if (a0.V(v, 0) < 5) CHECK((a.V.row(v) - a0.V.row(v)).norm() == 0);
  CHECK(r.moved_vertices < a.V.rows() / 4);
  // Nothing to do for surfaces apart.
  Mesh c = ball(2, 10, {30, 0, 0});
  CHECK(geo::separate_surfaces(a, c).rounds == 0);
}
