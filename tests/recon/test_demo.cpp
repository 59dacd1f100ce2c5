// recon::demo_organ, the demo's work on one organ, on an analytic organ with a known surface.
#include <doctest/doctest.h>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "recon/demo.h"
#include "recon/initial_surface.h"
#include "tests/support/sagittal.h"
#include "tests/support/untrained_model.h"
#include "recon/hot_start.h"

#include <filesystem>

using namespace pm;

TEST_CASE("demo_organ: every method in order, FE-ready, near the true surface, the fit closer than marching cubes") {
  geo::Mesh truth = geo::icosphere(5);  // an ellipsoid organ, semi-axes 30, 20, 15 mm
  truth.V.col(0) *= 30;
  truth.V.col(1) *= 20;
  truth.V.col(2) *= 15;
  const geo::Mask mask = test::sagittal_mask(truth, 5.0, 1.0, 6.0, 1);
  geo::LabelMap labels(mask.dims, mask.voxel_to_world);
  for (std::size_t i = 0; i < mask.data.size(); ++i) labels.data[i] = mask.data[i] ? 2 : 0;

  recon::DemoOptions options;
  options.fit.iterations = 200;
  options.fit.template_level = 3;
  options.distance_samples = 4000;
  const std::vector<recon::DemoResult> rows = recon::demo_organ(labels, {2}, "ellipsoid", &truth, options);
  REQUIRE(rows.size() == recon::kDemoMethods.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const recon::DemoResult& r = rows[k];
    CAPTURE(recon::demo_method_name(r.method));
    CHECK(r.method == recon::kDemoMethods[k]);
    CHECK(r.facts.report.fe_ready());
    CHECK(r.facts.native_dsc > 0.95);
    CHECK(r.seconds > 0);
    REQUIRE(r.to_truth.has_value());
    CHECK(r.to_truth->mean_symmetric < 1.0);  // 5 mm slices, 1 mm pixels
    const Json j = recon::to_json(r);
    CHECK(j.dump().find("\"distance_to_truth\"") != std::string::npos);
  }
  // The rows are what their names say: marching cubes and slice interpolation are the initial
  // surfaces, Taubin keeps the marching-cubes connectivity, the fit is the level-3 template.
  CHECK(rows[0].mesh.V == recon::initial_surface(labels, {2}, "ellipsoid").mesh.V);
  recon::InitialSurfaceOptions interpolated;
  interpolated.method = recon::SurfaceMethod::slice_interpolation;
  CHECK(rows[2].mesh.V == recon::initial_surface(labels, {2}, "ellipsoid", interpolated).mesh.V);
  CHECK(rows[1].mesh.F == rows[0].mesh.F);
  CHECK(rows[1].mesh.V != rows[0].mesh.V);
  CHECK(rows[3].facts.vertices == 642);
  CHECK(rows[3].to_truth->mean_symmetric < rows[0].to_truth->mean_symmetric);
  CHECK(rows[2].to_truth->mean_symmetric < rows[0].to_truth->mean_symmetric);

  // Without a truth there is no distance; an absent label is an InputError naming the source.
  const std::vector<recon::DemoResult> blind = recon::demo_organ(labels, {2}, "ellipsoid", nullptr, options);
  for (const auto& r : blind) CHECK_FALSE(r.to_truth.has_value());
  CHECK(recon::to_json(blind[0]).dump().find("distance_to_truth") == std::string::npos);
  CHECK(blind[3].mesh.V == rows[3].mesh.V);  // same seed, same fit
  CHECK_THROWS_WITH_AS(recon::demo_organ(labels, {7}, "ellipsoid.nii.gz", nullptr, options),
                       doctest::Contains("ellipsoid.nii.gz"), InputError);
}

TEST_CASE("demo_patient: the per-organ rows, then the hybrid row of the patient's reconstruction") {
  geo::Mesh truth = geo::icosphere(5);
  truth.V.col(0) *= 30;
  truth.V.col(1) *= 20;
  truth.V.col(2) *= 15;
  const geo::Mask mask = test::sagittal_mask(truth, 5.0, 1.0, 6.0, 1);
  geo::LabelMap labels(mask.dims, mask.voxel_to_world);
  for (std::size_t i = 0; i < mask.data.size(); ++i) labels.data[i] = mask.data[i] ? 2 : 0;
  const std::string path = (std::filesystem::temp_directory_path() / "pelvimesh_test_demo_patient.pmw").string();
  test::write_untrained_model(path, {.template_level = 3, .points = 400, .seed = 2});
  recon::TrainedModel model = recon::load_trained_model(path);

  recon::DemoOptions options;
  options.fit.iterations = 200;
  options.fit.template_level = 3;
  options.distance_samples = 4000;
  const recon::DemoPatient p = recon::demo_patient(labels, {{"uterus", 2}}, model, {truth}, "ellipsoid", options);
  REQUIRE(p.organs.size() == 1);
  const auto& rows = p.organs[0].rows;
  REQUIRE(rows.size() == recon::kDemoMethods.size() + 1);
  CHECK(rows.back().method == recon::DemoMethod::hybrid);
  CHECK(rows.back().iterations == options.hybrid.refine.iterations);
  CHECK(rows.back().mesh.V == p.hybrid.organs[0].fit.mesh.V);
  CHECK(rows.back().facts.report.fe_ready());
  REQUIRE(rows.back().to_truth.has_value());
  CHECK(rows.back().to_truth->mean_symmetric < rows[0].to_truth->mean_symmetric);
  CHECK_THROWS_AS(recon::demo_patient(labels, {{"uterus", 2}}, model, {truth, truth}, "ellipsoid", options), InputError);
}
