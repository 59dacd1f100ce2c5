// Mask cleaning before the surface and the fit (recon/initial_surface.h): parts that thick slices
// cut off from an organ are kept (and bridged by the fit), far components are dropped.
#include <doctest/doctest.h>

#include <cmath>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/inside.h"
#include "geometry/labels.h"
#include "geometry/mesh_checks.h"
#include "geometry/metrics.h"
#include "geometry/morphology.h"
#include "geometry/surface_distance.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/phantom/implicit.h"
#include "recon/phantom/swept_tube.h"
#include "tests/support/sagittal.h"

using namespace pm;

namespace {

// A body (radius 10 mm) along y that tapers into a thin tube (radius 1.8 mm) rising across the
// 5 mm slices (along x) at 30 degrees: partial volume drops the tube where its axis runs between
// two slice centres, so the mask falls apart into pieces, as the thin end of a rectum does.
geo::Mesh tapered_tube() {
  const int K = 81;
  geo::MatX3d C(K, 3);
  Eigen::VectorXd a(K);
  for (int i = 0; i < K; ++i) {
    const double s = i / double(K - 1), y = -30 + 60 * s;
    const double x = y > 0 ? std::tan(M_PI / 6) * y * std::min(1.0, y / 30.0) : 0.0;
    C.row(i) << x, y, 0;
    a[i] = s < 0.5 ? 10.0 : 10.0 - 8.2 * std::min(1.0, (s - 0.5) / 0.3);
  }
  return phantom::mesh_implicit(phantom::SweptTube(C, a, a, 8.0, 1.8), 0.7);
}

}  // namespace

TEST_CASE("initial surface: parts cut off by the slices are kept, far components dropped, --strict refuses") {
  const geo::Mesh tube = tapered_tube();
  REQUIRE(geo::check_mesh(tube).genus == 0);
  const geo::Mask mask = test::sagittal_mask(tube);
  const int pieces = geo::connected_components(mask, geo::Connectivity::six).count();
  REQUIRE(pieces > 1);
  const recon::InitialSurface kept = recon::initial_surface(mask, "tube");
  CHECK(kept.components == pieces);
  CHECK(kept.components_bridged == pieces - 1);
  CHECK(kept.voxels_removed == 0);
  CHECK(geo::count_foreground(kept.mask) == geo::count_foreground(mask));
  CHECK(geo::check_mesh(kept.mesh).components == 1);  // the initial surface is the largest part's
  recon::InitialSurfaceOptions alone;
  alone.bridge_gap_mm = -1;
  const recon::InitialSurface largest = recon::initial_surface(mask, "tube", alone);
  CHECK(largest.components_bridged == 0);
  CHECK(largest.voxels_removed > 0);
  CHECK(geo::connected_components(largest.mask, geo::Connectivity::six).count() == 1);

  // A blob 30 mm away is another object: dropped, with a warning.
  // (On a grid with a wider margin, so that the blob is inside it.)
  geo::Mesh far = geo::icosphere(3);
  far.V *= 4.0;
  far.V.rowwise() += Eigen::RowVector3d(0, -30, 45);
  geo::Mask both = test::sagittal_mask(tube, 5.0, 0.7, 50.0);
  const int wide_pieces = geo::connected_components(both, geo::Connectivity::six).count();
  REQUIRE(wide_pieces > 1);
  const geo::Mask blob = geo::voxelize(far, both.dims, both.voxel_to_world, {.supersample = 3});
  REQUIRE(geo::count_foreground(blob) > 0);
  for (std::size_t v = 0; v < both.data.size(); ++v) both.data[v] |= blob.data[v];
  const recon::InitialSurface dropped = recon::initial_surface(both, "tube+blob");
  CHECK(dropped.components == wide_pieces + 1);
  CHECK(dropped.components_bridged == wide_pieces - 1);
  CHECK(dropped.voxels_removed == geo::count_foreground(blob));
  bool warned = false;
  for (const std::string& w : dropped.warnings) warned |= w.find("dropped 1 of") != std::string::npos;
  CHECK(warned);
  recon::InitialSurfaceOptions strict;
  strict.strict = true;
  CHECK_THROWS_AS(recon::initial_surface(mask, "tube", strict), FileError);
}

TEST_CASE("fit: the template bridges the parts the slices cut off; dropping them leaves the thin end uncovered") {
  const geo::Mesh truth = tapered_tube();
  const geo::Mask mask = test::sagittal_mask(truth);
  recon::InitialSurfaceOptions interpolated;
  interpolated.method = recon::default_fit_target;
  auto fit = [&](double gap) {
    recon::InitialSurfaceOptions o = interpolated;
    o.bridge_gap_mm = gap;
    const recon::InitialSurface initial = recon::initial_surface(mask, "tube", o);
    return recon::fit_template(initial.mesh, recon::FitOptions{}, &initial.mask).mesh;
  };
  const geo::Mesh bridged = fit(0.0), cut = fit(-1.0);
  CHECK(geo::check_mesh(bridged).fe_ready());
  // The thin end of the truth: how much of it lies more than 2 mm from each result.
  const geo::SurfaceDistance to_bridged(bridged.V, bridged.F), to_cut(cut.V, cut.F);
  Rng rng(3);
  geo::MatX3d end(0, 3);
  for (Eigen::Index v = 0; v < truth.V.rows(); ++v)
    if (truth.V(v, 1) > 10.0) {
      end.conservativeResize(end.rows() + 1, 3);
      end.row(end.rows() - 1) = truth.V.row(v);
    }
  REQUIRE(end.rows() > 100);
  auto far_fraction = [&](const geo::SurfaceDistance& s) { return (s.distances(end).array() > 2.0).cast<double>().mean(); };
  Rng r1(1), r2(1);
  const geo::SurfaceDistances d_bridged = geo::surface_distances(bridged, truth, 20000, r1);
  const geo::SurfaceDistances d_cut = geo::surface_distances(cut, truth, 20000, r2);
  MESSAGE("thin tube: bridged mean " << d_bridged.mean_symmetric << " mm, max " << d_bridged.max << " mm, "
          << 100 * far_fraction(to_bridged) << "% of the thin end > 2 mm away; largest part only: mean "
          << d_cut.mean_symmetric << " mm, max " << d_cut.max << " mm, " << 100 * far_fraction(to_cut) << "%");
  CHECK(far_fraction(to_bridged) < 0.1);
  CHECK(far_fraction(to_cut) > 0.2);
  CHECK(d_bridged.max < 4.0);
  CHECK(d_bridged.mean_symmetric < d_cut.mean_symmetric);
}
