#include <doctest/doctest.h>

#include "common/error.h"
#include "geometry/inside.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_checks.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "tests/support/sagittal.h"

using namespace pm;

namespace {

// An ellipsoid organ (semi-axes 30, 20, 15 mm) as a sagittal MRI mask.
geo::Mask ellipsoid_mask() {
  geo::Mesh e = geo::icosphere(5);
  e.V.col(0) *= 30;
  e.V.col(1) *= 20;
  e.V.col(2) *= 15;
  return test::sagittal_mask(e, 5.0, 1.0, 6.0, 1);
}

}  // namespace

TEST_CASE("cold-start fit: closed genus-0 template on the organ, loss falls, deterministic by seed") {
  const geo::Mask mask = ellipsoid_mask();
  const recon::InitialSurface initial = recon::initial_surface(mask, "ellipsoid");
  recon::FitOptions options;
  options.iterations = 250;
  options.template_level = 3;
  options.log_every = 50;
  options.seed = 3;
  const recon::FitResult fit = recon::fit_template(initial.mesh, options, &initial.mask);
  const geo::MeshReport report = geo::check_mesh(fit.mesh);
  CHECK(report.boundary_edges == 0);
  CHECK(report.components == 1);
  CHECK(report.genus == 0);
  CHECK(report.outward);
  REQUIRE(fit.log.size() >= 2);
  CHECK(fit.log.back().total < 0.2 * fit.log.front().total);
  CHECK(fit.log.back().dsc > fit.log.front().dsc);
  CHECK(fit.final_terms.dsc > 0.9);
  // The canonical result maps exactly onto the world result.
  CHECK((fit.frame.to_world(fit.canonical.V) - fit.mesh.V).cwiseAbs().maxCoeff() < 1e-9);
  const recon::FitResult again = recon::fit_template(initial.mesh, options, &initial.mask);
  CHECK(again.mesh.V == fit.mesh.V);
  recon::FitOptions negative;
  negative.iterations = -1;
  CHECK_THROWS_AS(recon::fit_template(initial.mesh, negative), InputError);
}
