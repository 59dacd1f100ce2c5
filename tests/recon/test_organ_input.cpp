#include <doctest/doctest.h>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/surface_distance.h"
#include "recon/fit.h"
#include "recon/organ_input.h"
#include "recon/template_start.h"
#include "geometry/sampling.h"
#include "tests/support/sagittal.h"

using namespace pm;

namespace {

// An ellipsoid organ (semi-axes 30, 20, 15 mm, centred at (5, -3, 12) mm) as a sagittal MRI
// mask, and the same as label 3 of a label map with a second organ (label 1) beside it.
geo::Mesh ellipsoid() {
  geo::Mesh e = geo::icosphere(5);
  e.V.col(0) *= 30;
  e.V.col(1) *= 20;
  e.V.col(2) *= 15;
  e.V.rowwise() += Eigen::RowVector3d(5, -3, 12);
  return e;
}

geo::LabelMap with_neighbour(const geo::Mask& organ) {
  geo::LabelMap labels(organ.dims, organ.voxel_to_world, 0);
  for (std::size_t i = 0; i < organ.size(); ++i) labels.data[i] = organ.data[i] ? 3 : 0;
  labels.at(1, 1, 1) = 1;
  return labels;
}

}  // namespace

TEST_CASE("organ input: points on the initial surface in the fit's canonical frame, unit outward normals") {
  const geo::Mask mask = test::sagittal_mask(ellipsoid(), 5.0, 1.0, 6.0, 1);
  recon::OrganInputOptions options;
  options.points = 1500;
  options.seed = 4;
  const recon::OrganInput in = recon::make_organ_input(mask, "ellipsoid", options);
  REQUIRE(in.points.rows() == 1500);
  REQUIRE(in.normals.rows() == 1500);
  // The default surface is the one the fit fits (slice interpolation).
  const recon::InitialSurface fit_surface = recon::initial_surface(mask, "ellipsoid", recon::default_organ_surface());
  CHECK(in.initial.mesh.V == fit_surface.mesh.V);
  CHECK(recon::default_organ_surface().method == recon::default_fit_target);
  // The frame is the fit target's (a hot start computed in it is valid for fit_template).
  Rng rng(0);
  const recon::FitTarget target = recon::make_fit_target(in.initial.mesh, &in.initial.mask, recon::FitOptions{}, rng);
  CHECK(target.frame.center == in.frame.center);
  CHECK(target.frame.scale == in.frame.scale);
  // The points lie on the canonical initial surface, inside the unit ball.
  const geo::MatX3d canonical = in.frame.to_canonical(in.initial.mesh.V);
  const geo::SurfaceDistance surface(canonical, in.initial.mesh.F);
  CHECK(surface.distances(in.points).maxCoeff() < 1e-9);
  CHECK(in.points.rowwise().norm().maxCoeff() <= 1.0 + 1e-12);
  // Unit normals, pointing away from the centre on this convex organ.
  CHECK((in.normals.rowwise().norm().array() - 1.0).abs().maxCoeff() < 1e-9);
  CHECK((in.points.array() * in.normals.array()).rowwise().sum().minCoeff() > 0.0);
}

TEST_CASE("organ input: deterministic by seed; the label map and mask forms agree") {
  const geo::Mask mask = test::sagittal_mask(ellipsoid(), 5.0, 1.0, 6.0, 1);
  recon::OrganInputOptions options;
  options.points = 500;
  const recon::OrganInput a = recon::make_organ_input(mask, "m", options);
  const recon::OrganInput b = recon::make_organ_input(with_neighbour(mask), 3, "m", options);
  CHECK(a.points == b.points);
  CHECK(a.normals == b.normals);
  CHECK(a.initial.mask.data == b.initial.mask.data);
  options.seed = 1;
  const recon::OrganInput c = recon::make_organ_input(mask, "m", options);
  CHECK(c.points != a.points);
}

TEST_CASE("organ input: bad input names the source") {
  const geo::Mask mask = test::sagittal_mask(ellipsoid(), 5.0, 1.0, 6.0, 1);
  const geo::LabelMap labels = with_neighbour(mask);
  try {
    (void)recon::make_organ_input(labels, 7, "case.nii.gz");
    FAIL("an absent label must throw");
  } catch (const FileError& e) {
    CHECK(std::string(e.what()).find("case.nii.gz") != std::string::npos);
    CHECK(std::string(e.what()).find("absent") != std::string::npos);
  }
  recon::OrganInputOptions none;
  none.points = 0;
  CHECK_THROWS_AS(recon::make_organ_input(mask, "m", none), InputError);
}

TEST_CASE("ellipsoid start: a symmetric stretch that recovers a sphere's radius and centre") {
  const geo::Mesh unit = geo::icosphere(4);
  geo::Mesh sphere = geo::icosphere(5);
  sphere.V = sphere.V * 2.5;
  sphere.V.rowwise() += Eigen::RowVector3d(1, -2, 3);
  Rng rng(3);
  const geo::SurfaceSamples s = geo::sample_surface(sphere.V, sphere.F, 20000, rng);
  const geo::MatX3d start = recon::ellipsoid_start(unit.V, s.points);
  const geo::MatX3d radial = start.rowwise() - Eigen::RowVector3d(1, -2, 3);
  CHECK((radial.rowwise().norm().array() - 2.5).abs().maxCoeff() < 0.05);
  // No rotation: each vertex keeps its direction.
  CHECK((radial.rowwise().normalized() - unit.V).rowwise().norm().maxCoeff() < 0.02);
  CHECK_THROWS_AS(recon::ellipsoid_start(unit.V, geo::MatX3d(0, 3)), InputError);
}

TEST_CASE("initial surface: label 0 (the background) and an interpolation beyond max_voxels are refused, naming the source") {
  const geo::Mask mask = test::sagittal_mask(ellipsoid(), 5.0, 1.0, 6.0, 1);
  const geo::LabelMap labels = with_neighbour(mask);
  try {
    (void)recon::initial_surface(labels, {3, 0}, "case.nii.gz");
    FAIL("label 0 must throw");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "case.nii.gz: label 0 is the background, not an organ");
  }
  recon::InitialSurfaceOptions o;
  o.method = recon::SurfaceMethod::slice_interpolation;
  o.max_voxels = 1000;
  try {
    (void)recon::initial_surface(labels, {3}, "case.nii.gz", o);
    FAIL("the interpolation must exceed 1000 voxels");
  } catch (const LimitError& e) {
    CHECK(e.limit() == "max-voxels");
    CHECK(std::string(e.what()).rfind("case.nii.gz: the slice interpolation", 0) == 0);
  }
}
