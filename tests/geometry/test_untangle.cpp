#include <doctest/doctest.h>


#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_checks.h"
#include "geometry/self_intersection.h"
#include "geometry/untangle.h"

using namespace pm;

TEST_CASE("untangle: a clean mesh is returned unchanged") {
  const geo::Mesh sphere = geo::icosphere(3);
  const geo::UntangleResult r = geo::untangle(sphere);
  CHECK(r.pairs_before == 0);
  CHECK(r.pairs_after == 0);
  CHECK(r.rounds == 0);
  CHECK(r.moved_vertices == 0);
  CHECK(r.mesh.V == sphere.V);
  CHECK(r.mesh.F == sphere.F);
}

TEST_CASE("untangle: a vertex pushed through the opposite side is pulled back, the rest stays") {
  geo::Mesh mesh = geo::icosphere(3);
  mesh.V.row(0) = -1.3 * mesh.V.row(0);  // through the centre and out of the far side
  REQUIRE(!geo::self_intersections(mesh).empty());
  const geo::UntangleResult r = geo::untangle(mesh);
  CHECK(r.pairs_before > 0);
  CHECK(r.pairs_after == 0);
  CHECK(geo::self_intersections(r.mesh).empty());
  const geo::MeshReport report = geo::check_mesh(r.mesh);
  CHECK(report.fe_ready());
  CHECK(r.mesh.F == mesh.F);
  // Only a patch moves: most vertices keep their exact positions.
  int unchanged = 0;
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) unchanged += mesh.V.row(v) == r.mesh.V.row(v) ? 1 : 0;
  CHECK(r.moved_vertices == mesh.V.rows() - unchanged);
  CHECK(unchanged > mesh.V.rows() * 3 / 4);
  CHECK(r.max_displacement > 1.0);  // vertex 0 came back across the sphere
  // Deterministic.
  CHECK(geo::untangle(mesh).mesh.V == r.mesh.V);
}

TEST_CASE("untangle: a cap pushed through the far side is pulled back") {
  geo::Mesh mesh = geo::icosphere(4);
  // Push a whole cap (dot with the pole > 0.9) through the sphere so that it comes out of the
  // far side: the cap's faces cross the far cap's faces and long faces span the interior.
  const Eigen::RowVector3d pole = mesh.V.row(0).normalized();
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
    if (mesh.V.row(v).dot(pole) > 0.9) mesh.V.row(v) -= 1.85 * pole;
  const int before = static_cast<int>(geo::self_intersections(mesh).size());
  REQUIRE(before > 0);
  const geo::UntangleResult r = geo::untangle(mesh);
  CHECK(r.pairs_before == before);
  CHECK(r.pairs_after == 0);
  CHECK(geo::check_mesh(r.mesh).fe_ready());
  CHECK(r.moved_vertices < mesh.V.rows() / 4);
}

TEST_CASE("untangle: invalid options throw") {
  const geo::Mesh sphere = geo::icosphere(1);
  CHECK_THROWS_AS(geo::untangle(sphere, {.steps = 0}), InputError);
  CHECK_THROWS_AS(geo::untangle(sphere, {.lambda = 0.0}), InputError);
  CHECK_THROWS_AS(geo::untangle(sphere, {.lambda = 1.5}), InputError);
}
