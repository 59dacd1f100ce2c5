// Hybrid inference on phantoms: organs 0.5 mm apart and labels that touch stay apart; the network
// alone is returned as it is; bad requests are refused. A small untrained model stands in for
// the bundled one (the pipeline is under test, not the training: tests/recon/test_train*.cpp).
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "geometry/metrics.h"
#include "geometry/surface_contacts.h"
#include "recon/phantom/phantom.h"
#include "recon/reconstruct.h"
#include "tests/support/untrained_model.h"

using namespace pm;

namespace {

recon::TrainedModel small_model() {
  const std::string path = (std::filesystem::temp_directory_path() / "pelvimesh_test_reconstruct.pmw").string();
  test::write_untrained_model(path, {.template_level = 4, .points = 512, .seed = 3, .name = "untrained"});
  return recon::load_trained_model(path);
}

const std::vector<recon::OrganRequest> pelvis = {{"bladder", 1}, {"uterus", 2}, {"rectum", 3}};

// One organ on an isotropic 1 mm grid: an ellipsoid (semi-axes 20, 14, 10 mm), or the same with a
// second lobe (a ball of radius 9 mm) on a neck along x, a shape no ellipsoid comes near.
geo::LabelMap one_organ(bool lobed) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.block<3, 1>(0, 3) = Eigen::Vector3d(-40, -25, -20);
  geo::LabelMap labels({90, 50, 40}, A, 0);
  for (int k = 0; k < 40; ++k)
    for (int j = 0; j < 50; ++j)
      for (int i = 0; i < 90; ++i) {
        const Eigen::Vector3d x = labels.world(i, j, k);
        const bool body = (x.array() / Eigen::Array3d(20, 14, 10)).matrix().squaredNorm() <= 1;
        const bool neck = x.x() > 0 && x.x() < 32 && x.y() * x.y() + x.z() * x.z() <= 16;
        const bool lobe = (x - Eigen::Vector3d(36, 0, 0)).squaredNorm() <= 81;
        if (body || (lobed && (neck || lobe))) labels.at(i, j, k) = 1;
      }
  return labels;
}

// Short schedules, so that the test shows the choice and not the optimisation. Without the cold
// fallback, which 30 extended iterations of an untrained model below native DSC 0.98 would
// trip; it has its own checks.
recon::ReconstructOptions short_schedules() {
  recon::ReconstructOptions o;
  o.refine = recon::hot_start_refinement(10);
  o.extended_iterations = 30;
  o.cold_fallback = false;
  return o;
}

}  // namespace

TEST_CASE("reconstruct: a phantom pelvis (organs 0.5 mm apart) comes out FE-ready, close to the truth, organs apart") {
  const phantom::Subject subject = phantom::generate_subject(5, 0);
  recon::TrainedModel model = small_model();
  recon::ReconstructOptions hot;  // the paper's 100 iterations: the untrained model starts far from the data
  hot.far_start_voxels = 0;
  hot.far_start_hd95_voxels = 0;
  hot.min_native_dsc = 0;
  hot.extend_folded = false;
  const recon::Reconstruction r = recon::reconstruct(subject.labels, pelvis, model, hot, "phantom");
  REQUIRE(r.organs.size() == 3);
  for (int k = 0; k < 3; ++k) {
    const recon::OrganReconstruction& o = r.organs[static_cast<std::size_t>(k)];
    INFO(o.name << ": " << o.report.summary());
    CHECK(o.report.fe_ready());
    CHECK(o.known);
    CHECK(o.fit.iterations == 100);
    Rng rng(1);
    const geo::SurfaceDistances d = geo::surface_distances(o.fit.mesh, subject.surfaces[static_cast<std::size_t>(k)], 5000, rng);
    INFO("mean distance to the truth " << d.mean_symmetric << " mm");
    CHECK(d.mean_symmetric < 1.0);
    CHECK(geo::dice_against_mask(o.fit.mesh, o.input.initial.mask) > 0.95);
  }
  for (const auto& c : r.contacts) {
    CHECK(c.crossing_pairs == 0);
    CHECK_FALSE(c.contained);
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      CHECK_FALSE(geo::surface_contact(r.organs[static_cast<std::size_t>(a)].fit.mesh,
                                       r.organs[static_cast<std::size_t>(b)].fit.mesh).touching());
  CHECK(r.fe_ready());
}

TEST_CASE("reconstruct: two labels that touch along a wavy, oblique interface do not interpenetrate") {
  // An ellipsoid cut in two by a wavy plane tilted against the 5 mm slices, on a sagittal-like
  // 0.7 x 0.7 x 5 mm grid: the labels share every voxel face of the cut.
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A(0, 0) = A(1, 1) = 0.7;
  A(2, 2) = 5.0;
  A.block<3, 1>(0, 3) = Eigen::Vector3d(-40, -30, -42);
  geo::LabelMap labels({115, 87, 18}, A, 0);
  for (int k = 0; k < 18; ++k)
    for (int j = 0; j < 87; ++j)
      for (int i = 0; i < 115; ++i) {
        const Eigen::Vector3d x = labels.world(i, j, k);
        if ((x.array() / Eigen::Array3d(32, 22, 30)).matrix().squaredNorm() > 1) continue;
        labels.at(i, j, k) = x.x() - 0.3 * x.z() + 3.0 * std::sin(x.y() / 6.0) < 0 ? 1 : 2;
      }
  recon::TrainedModel model = small_model();
  // The untrained model starts far from the data: the far-start schedule (1000 iterations)
  // applies, as it would for a user (with 100 iterations the surfaces reach native DSC ~0.96).
  recon::ReconstructOptions apart;
  const recon::Reconstruction r = recon::reconstruct(labels, {{"left", 1}, {"right", 2}}, model, apart, "touching");
  REQUIRE(r.organs.size() == 2);
  CHECK_FALSE(r.organs[0].known);  // names the model does not know: organ-agnostic slot
  for (const auto& o : r.organs) {
    CHECK(o.report.fe_ready());
    CHECK(geo::dice_against_mask(o.fit.mesh, o.input.initial.mask) > 0.98);
  }
  CHECK_FALSE(geo::surface_contact(r.organs[0].fit.mesh, r.organs[1].fit.mesh).touching());
  CHECK(r.fe_ready());
  // Without the exclusion term and the repair, the two surfaces cross along the interface.
  recon::ReconstructOptions together;
  together.separate_organs = false;
  together.far_start_voxels = 0;
  together.far_start_hd95_voxels = 0;
  together.min_native_dsc = 0;
  together.extend_folded = false;
  const recon::Reconstruction crossed = recon::reconstruct(labels, {{"left", 1}, {"right", 2}}, model, together, "touching");
  REQUIRE(crossed.contacts.size() == 1);
  CHECK(crossed.contacts[0].crossing_pairs > 100);
  CHECK_FALSE(crossed.fe_ready());
}

TEST_CASE("reconstruct: a start far from the data gets the extended schedule, a near one does not") {
  recon::TrainedModel model = small_model();
  const recon::ReconstructOptions options = short_schedules();
  const recon::Reconstruction near = recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, options, "ellipsoid");
  const recon::Reconstruction far = recon::reconstruct(one_organ(true), {{"bladder", 1}}, model, options, "lobed");
  const recon::OrganReconstruction& n = near.organs[0];
  const recon::OrganReconstruction& f = far.organs[0];
  // The thresholds are one voxel (1 mm here) on average and three at the HD95; the start's
  // distances are the ones metrics.h measures.
  CHECK(n.far_start_mm == doctest::Approx(1.0));
  CHECK(f.far_start_mm == doctest::Approx(1.0));
  CHECK(f.far_start_hd95_mm == doctest::Approx(3.0));
  Rng rng(options.seed);
  const geo::Mesh start{f.input.frame.to_world(f.start), geo::icosphere(model.template_level).F};
  const geo::SurfaceDistances start_d = geo::surface_distances(start, f.input.initial.mesh, 5000, rng);
  CHECK(f.start_distance_mm == doctest::Approx(start_d.mean_symmetric));
  CHECK(f.start_hd95_mm == doctest::Approx(start_d.hd95));
  CHECK(n.start_hd95_mm < 3.0);
  CHECK(f.start_hd95_mm > 3.0);
  INFO("start distances: ellipsoid " << n.start_distance_mm << " mm, lobed " << f.start_distance_mm << " mm");
  CHECK(n.start_distance_mm > 0);
  CHECK(n.start_distance_mm < 1.0);
  CHECK(f.start_distance_mm > 2.0);
  CHECK(n.schedule == recon::RefineSchedule::hot);
  CHECK(n.fit.iterations == 10);
  CHECK(f.schedule == recon::RefineSchedule::extended);
  // The extended budget. The fit's own rerun below native DSC 0.98 (its test case is below) may
  // follow with twice it: whether this small model's 30 iterations reach 0.98 depends on the
  // build's rounding (they do in the release build, not under the sanitizers since session 13).
  CHECK(f.fit.iterations == (f.fit.retry.ran && f.fit.retry.kept ? 60 : 30));
  CHECK(f.fit.iterations_run == (f.fit.retry.ran ? 90 : 30));
  CHECK(std::string(recon::schedule_name(f.schedule)) == "extended");
  CHECK(n.extended_by == recon::ExtendedBy::none);
  CHECK(f.extended_by == recon::ExtendedBy::start_mean);  // the first rule that holds
  CHECK(std::string(recon::extended_by_name(f.extended_by)) == "start_mean");
  CHECK(f.report.fe_ready());

  // Either rule alone extends it: the mean's, or the HD95's (a part of the organ the start misses).
  // The DSC rule is off in both, so that neither passes by it (this small model's 10-iteration
  // result would trip it).
  recon::ReconstructOptions by_mean = options, by_hd95 = options;
  by_mean.far_start_hd95_voxels = 0;
  by_hd95.far_start_voxels = 0;
  by_mean.min_native_dsc = 0;
  by_hd95.min_native_dsc = 0;
  for (const auto* o : {&by_mean, &by_hd95}) {
    const recon::OrganReconstruction r = recon::reconstruct(one_organ(true), {{"bladder", 1}}, model, *o, "lobed").organs[0];
    CHECK(r.schedule == recon::RefineSchedule::extended);
    CHECK(r.extended_by == (o == &by_mean ? recon::ExtendedBy::start_mean : recon::ExtendedBy::start_hd95));
    CHECK(r.fit.iterations == 30);
  }
  // Neither rule, but the short refinement leaves the surface below the native DSC asked for:
  // done again with the extended schedule (a DSC above 1 asks for it whatever the surface).
  recon::ReconstructOptions by_dsc = options;
  by_dsc.far_start_voxels = 0;
  by_dsc.far_start_hd95_voxels = 1e9;
  by_dsc.min_native_dsc = 1.5;
  const recon::OrganReconstruction d = recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, by_dsc, "ellipsoid").organs[0];
  CHECK(d.hot_native_dsc == doctest::Approx(geo::dice_against_mask(n.fit.mesh, n.input.initial.mask)));
  CHECK(d.schedule == recon::RefineSchedule::extended);
  CHECK(d.extended_by == recon::ExtendedBy::native_dsc);
  // The extended run is the cold fit, with its own retry below the same DSC (FitOptions::
  // min_native_dsc): from the start again with twice its iterations, which this DSC asks for too.
  CHECK(d.fit.retry.ran);
  CHECK(d.fit.retry.iterations == 60);
  CHECK(d.fit.iterations == (d.fit.retry.kept ? 60 : 30));
  CHECK(d.fit.iterations_run == 100);  // the hot run's 10 too
  CHECK(d.fit.retry.first_native_dsc > 0);
  CHECK(d.report.fe_ready());
  CHECK_FALSE(d.cold_fallback.ran);
  // The cold fallback: the extended run ended below the DSC asked for, so the cold fit runs from
  // its own start with the same budget and its retry (the extended run has none then), and
  // replaces it when its DSC is higher (whether it is depends on the build's rounding for these
  // short runs: both outcomes are checked, on two shapes).
  for (const bool lobed : {false, true}) {
    INFO((lobed ? "lobed" : "ellipsoid"));
    recon::ReconstructOptions with = by_dsc;
    with.cold_fallback = true;
    const recon::OrganReconstruction c = recon::reconstruct(one_organ(lobed), {{"bladder", 1}}, model, with, "o").organs[0];
    REQUIRE(c.cold_fallback.ran);
    recon::FitOptions extended = with.refine;  // the extended run, as reconstruct makes it
    extended.iterations = with.extended_iterations;
    extended.coarse_from_start = true;
    extended.coarse_levels = with.extended_coarse_levels;
    extended.min_native_dsc = 0;
    extended.seed = with.seed;
    extended.template_level = model.template_level;
    const recon::FitResult x = recon::fit_template(c.input.initial.mesh, extended, &c.input.initial.mask, &c.start);
    CHECK(c.cold_fallback.extended_native_dsc == x.final_terms.dsc);
    recon::FitOptions cold;
    cold.iterations = with.extended_iterations;
    cold.min_native_dsc = with.min_native_dsc;
    cold.seed = with.seed;
    cold.template_level = model.template_level;
    const recon::FitResult direct = recon::fit_template(c.input.initial.mesh, cold, &c.input.initial.mask);
    CHECK(direct.retry.ran);  // DSC 1.5 asks for it
    CHECK(c.cold_fallback.cold_native_dsc == direct.final_terms.dsc);
    CHECK(c.cold_fallback.kept == (direct.final_terms.dsc > x.final_terms.dsc &&
                                    direct.self_intersections <= x.self_intersections));
    INFO("extended " << x.final_terms.dsc << ", cold " << direct.final_terms.dsc);
    if (c.cold_fallback.kept) {
      CHECK(c.schedule == recon::RefineSchedule::cold);
      CHECK(std::string(recon::schedule_name(c.schedule)) == "cold");
      CHECK(c.fit.mesh.V == direct.mesh.V);
    } else {
      CHECK(c.schedule == recon::RefineSchedule::extended);
      CHECK(c.fit.mesh.V == x.mesh.V);
    }
    CHECK(c.fit.final_terms.dsc >= x.final_terms.dsc);
    CHECK(c.fit.iterations_run == 10 + 30 + direct.iterations_run);  // hot, extended, cold with its retry
    CHECK(c.report.fe_ready());
  }
  by_dsc.min_native_dsc = 0.9;
  const recon::OrganReconstruction k = recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, by_dsc, "ellipsoid").organs[0];
  REQUIRE(k.hot_native_dsc > 0.9);
  CHECK(k.schedule == recon::RefineSchedule::hot);
  CHECK(k.fit.iterations == 10);
  CHECK_FALSE(k.fit.retry.ran);  // the short run never retries by itself: the rule above decides
  CHECK(k.fit.iterations_run == 10);
  by_dsc.cold_fallback = true;  // a hot run is never followed by the cold fallback
  CHECK_FALSE(recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, by_dsc, "ellipsoid").organs[0].cold_fallback.ran);
  // Neither start rule nor the DSC's, but the short refinement folds (crossing faces untangled at
  // its end; the untrained model's rectum in the pelvis does): done again with the extended schedule, unless
  // extend_folded is off. The hot run's folds are reported either way.
  recon::ReconstructOptions by_fold = options;
  by_fold.far_start_voxels = 0;
  by_fold.far_start_hd95_voxels = 0;
  by_fold.min_native_dsc = 0;
  const geo::LabelMap pelvis_labels = phantom::generate_subject(5, 0).labels;
  const recon::Reconstruction pelvis_r = recon::reconstruct(pelvis_labels, pelvis, model, by_fold, "phantom");
  for (const auto& o : pelvis_r.organs)  // each organ by its own folds
    CHECK((o.extended_by == recon::ExtendedBy::folded) == (o.hot_folded_pairs > 0));
  const recon::OrganReconstruction& folded = pelvis_r.organs[2];
  REQUIRE(folded.hot_folded_pairs > 0);
  CHECK(folded.extended_by == recon::ExtendedBy::folded);
  CHECK(folded.schedule == recon::RefineSchedule::extended);
  CHECK(folded.fit.iterations == 30);
  CHECK(folded.report.fe_ready());
  by_fold.extend_folded = false;
  const recon::OrganReconstruction kept = recon::reconstruct(pelvis_labels, pelvis, model, by_fold, "phantom").organs[2];
  CHECK(kept.hot_folded_pairs == folded.hot_folded_pairs);
  CHECK(kept.fit.self_intersections_fitted == folded.hot_folded_pairs);
  CHECK(kept.extended_by == recon::ExtendedBy::none);
  CHECK(kept.schedule == recon::RefineSchedule::hot);
  CHECK(kept.fit.iterations == 10);
  // Disabled (all four rules off), or nothing to extend (the network alone; a budget no longer than the hot one).
  recon::ReconstructOptions exact = options;
  exact.far_start_voxels = 0;
  exact.far_start_hd95_voxels = 0;
  exact.min_native_dsc = 0;
  exact.extend_folded = false;
  const recon::OrganReconstruction e = recon::reconstruct(one_organ(true), {{"bladder", 1}}, model, exact, "lobed").organs[0];
  CHECK(e.schedule == recon::RefineSchedule::hot);
  CHECK(e.fit.iterations == 10);
  CHECK(e.far_start_mm == 0);
  CHECK(e.far_start_hd95_mm == 0);
  CHECK(e.start_distance_mm == doctest::Approx(f.start_distance_mm));
  CHECK(e.start_hd95_mm == doctest::Approx(f.start_hd95_mm));
  recon::ReconstructOptions alone = options;
  alone.refine.iterations = 0;
  const recon::OrganReconstruction a = recon::reconstruct(one_organ(true), {{"bladder", 1}}, model, alone, "lobed").organs[0];
  CHECK(a.schedule == recon::RefineSchedule::hot);
  CHECK(a.fit.iterations == 0);
  recon::ReconstructOptions shorter = options;
  shorter.extended_iterations = 5;
  CHECK(recon::reconstruct(one_organ(true), {{"bladder", 1}}, model, shorter, "lobed").organs[0].fit.iterations == 10);
  recon::ReconstructOptions bad = options;
  bad.far_start_voxels = -1;
  CHECK_THROWS_AS(recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, bad, "ellipsoid"), InputError);
  bad = options;
  bad.far_start_hd95_voxels = -1;
  CHECK_THROWS_AS(recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, bad, "ellipsoid"), InputError);
  bad = options;
  bad.min_native_dsc = -0.5;
  CHECK_THROWS_AS(recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, bad, "ellipsoid"), InputError);
  bad = options;
  bad.extended_iterations = -1;
  CHECK_THROWS_AS(recon::reconstruct(one_organ(false), {{"bladder", 1}}, model, bad, "ellipsoid"), InputError);
}

TEST_CASE("reconstruct: the network alone, and bad requests") {
  const phantom::Subject subject = phantom::generate_subject(5, 1);
  recon::TrainedModel model = small_model();
  recon::ReconstructOptions alone;
  alone.refine.iterations = 0;
  const recon::Reconstruction r = recon::reconstruct(subject.labels, {{"bladder", 1}}, model, alone, "phantom");
  REQUIRE(r.organs.size() == 1);
  const recon::OrganReconstruction& o = r.organs[0];
  CHECK(o.fit.iterations == 0);
  CHECK((o.fit.canonical.V - o.start).cwiseAbs().maxCoeff() < 1e-6);  // the prediction, untouched
  CHECK_THROWS_AS(recon::reconstruct(subject.labels, {}, model, {}, "phantom"), InputError);
  CHECK_THROWS_AS(recon::reconstruct(subject.labels, {{"a", 1}, {"a", 2}}, model, {}, "phantom"), InputError);
  CHECK_THROWS_AS(recon::reconstruct(subject.labels, {{"a", 1}, {"b", 1}}, model, {}, "phantom"), InputError);
  CHECK_THROWS_WITH_AS(recon::reconstruct(subject.labels, {{"bladder", 9}}, model, {}, "phantom.nii.gz"),
                       doctest::Contains("phantom.nii.gz"), FileError);
}

