#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include <Eigen/Geometry>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/mesh_measures.h"
#include "geometry/metrics.h"
#include "geometry/surface_distance.h"
#include "recon/hot_start.h"
#include "recon/train/samples.h"
#include "recon/train/trainer.h"
#include "tests/support/synthetic_set.h"

using namespace pm;
namespace train = pm::recon::train;
namespace fs = std::filesystem;

namespace {

train::SampleOptions quick_samples(const std::string& cache) {
  train::SampleOptions o = train::quick_options().samples;
  o.pseudo.fit.template_level = 3;
  o.pseudo.cache_dir = cache;
  o.k = 8;
  o.cells_per_axis = 4;
  o.seed = 5;
  return o;
}

}  // namespace

TEST_CASE("samples: variant 0 is the batch inference makes for the same mask; the pseudo-label in its frame") {
  const test::SyntheticSet s = test::synthetic_set("samples", 2, 1);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const geo::IcosphereHierarchy ico = geo::icosphere_hierarchy(3);
  const geo::Mesh& sphere = ico.levels[3];
  train::SampleOptions options = quick_samples((fs::path(s.dir) / "cache").string());
  options.augment.variants = 2;
  const train::PreparedSet p = train::prepare_samples(set, {0, 1, 2}, {0, 1, 0}, sphere.V, sphere.F, options);
  // Train cases get 1 + 2 variants, the val case only its own mask.
  REQUIRE(p.samples.size() + static_cast<std::size_t>(p.variants_skipped) == 7);
  CHECK(p.variants_skipped == 0);
  CHECK(p.pseudo_fitted == 3);
  const train::Sample& own = p.samples[3];
  CHECK(own.case_index == 1);
  CHECK(own.variant == 0);
  CHECK(own.organ_slot == 1);
  // Inference on the same file (recon/hot_start.h): the same points, normals and frame.
  const train::TrainingCase& c = set.cases[1];
  recon::TrainedModel tm;
  tm.points = options.input.points;
  const recon::OrganInput input = recon::make_organ_input(geo::read_label_map(c.mask), c.label, c.mask, tm.input_options());
  const nn::Batch batch = recon::organ_batch(input, 1);
  CHECK(batch.points == own.batch.points);
  CHECK(batch.normals == own.batch.normals);
  CHECK(batch.cloud_offsets == own.batch.cloud_offsets);
  CHECK(batch.organ == own.batch.organ);
  CHECK(own.frame.center == input.frame.center);
  CHECK(own.frame.scale == input.frame.scale);
  CHECK(own.base == recon::base_vertices(options.base, sphere.V, input));
  // The pseudo-label lies on the organ's initial surface (canonical units: ~1 = the organ's radius).
  const geo::SurfaceDistance initial(input.frame.to_canonical(input.initial.mesh.V), input.initial.mesh.F);
  CHECK(initial.distances(own.label).mean() < 0.03);
  // Stage 2's target is make_fit_target's for the fit's options and seed.
  Rng rng(options.pseudo.fit.seed);
  const recon::FitTarget target = recon::make_fit_target(input.initial.mesh, &input.initial.mask, options.pseudo.fit, rng);
  CHECK(target.target.points == own.target->points);
  // An augmented variant: its label sits on its own (re-rasterised) surface, in its own frame.
  const train::Sample& augmented = p.samples[4];
  CHECK(augmented.variant == 1);
  CHECK(augmented.case_index == 1);
  CHECK(augmented.batch.points != own.batch.points);
  const geo::MatX3d q = augmented.target->points.cast<double>();  // samples of its initial surface
  double sum = 0;
  for (Eigen::Index i = 0; i < augmented.label.rows(); ++i)
    sum += std::sqrt((q.rowwise() - augmented.label.row(i)).rowwise().squaredNorm().minCoeff());
  CHECK(sum / augmented.label.rows() < 0.05);
  // Deterministic: the same samples again (from the cache).
  const train::PreparedSet again = train::prepare_samples(set, {0, 1, 2}, {0, 1, 0}, sphere.V, sphere.F, options);
  CHECK(p.samples_cached == 0);
  CHECK(again.pseudo_cached == 3);
  CHECK(again.samples_cached == 3);
  REQUIRE(again.samples.size() == p.samples.size());
  for (std::size_t i = 0; i < p.samples.size(); ++i) {
    CHECK(again.samples[i].variant == p.samples[i].variant);
    CHECK(again.samples[i].batch.points == p.samples[i].batch.points);
    CHECK(again.samples[i].batch.normals == p.samples[i].batch.normals);
    CHECK(again.samples[i].label == p.samples[i].label);
    CHECK(again.samples[i].base == p.samples[i].base);
    CHECK(again.samples[i].target->points == p.samples[i].target->points);
    CHECK(again.samples[i].target->normals == p.samples[i].target->normals);
    CHECK(again.samples[i].frame.center == p.samples[i].frame.center);
  }
  // Without a cache folder nothing is stored and the samples are the same.
  train::SampleOptions uncached = options;
  uncached.pseudo.cache_dir.clear();
  const train::PreparedSet fresh = train::prepare_samples(set, {0, 1, 2}, {0, 1, 0}, sphere.V, sphere.F, uncached);
  CHECK(fresh.pseudo_fitted == 3);
  REQUIRE(fresh.samples.size() == p.samples.size());
  CHECK(fresh.samples[4].label == p.samples[4].label);
}

TEST_CASE("augmentation: a small rotation and scaling about the centroid, a tilted phase-shifted re-rasterisation") {
  train::AugmentOptions options;
  Rng rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    const train::Augmentation a = train::draw_augmentation(Eigen::Vector3d(1, 2, 3), options, rng);
    CHECK(a.rotation_deg <= 10.0);
    CHECK((a.scaling.array() - 1.0).abs().maxCoeff() <= 0.1);
    const Eigen::Matrix3d R = a.A * a.scaling.cwiseInverse().asDiagonal();
    CHECK((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0)) * 180 / std::numbers::pi == doctest::Approx(a.rotation_deg).epsilon(1e-6));
    const geo::MatX3d c = Eigen::RowVector3d(1, 2, 3);
    CHECK((train::augmented_vertices(a, c) - c).norm() < 1e-12);  // the centre stays
  }
  geo::Mesh organ = geo::icosphere(4);
  organ.V = organ.V.array().rowwise() * Eigen::RowVector3d(25, 18, 14).array();
  options.supersample = 3;
  const geo::LabelMap m1 = train::augmented_label_map(organ, options, rng);
  const geo::LabelMap m2 = train::augmented_label_map(organ, options, rng);
  CHECK(m1.voxel_to_world != m2.voxel_to_world);  // another tilt and phase
  // Each mask holds the organ's volume (partial volume, 5 mm slices: within a few percent).
  const double volume = geo::signed_volume(organ);
  for (const auto* m : {&m1, &m2}) {
    std::int64_t n = 0;
    for (auto v : m->data) n += v == 1;
    CHECK(static_cast<double>(n) * m->voxel_volume() == doctest::Approx(volume).epsilon(0.06));
  }
}

TEST_CASE("samples: variant v is the same whatever the number of variants, and cached per variant") {
  const test::SyntheticSet s = test::synthetic_set("variants", 1, 0);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const geo::IcosphereHierarchy ico = geo::icosphere_hierarchy(3);
  const geo::Mesh& sphere = ico.levels[3];
  train::SampleOptions options = quick_samples((fs::path(s.dir) / "cache").string());
  options.augment.variants = 1;
  const train::PreparedSet one = train::prepare_samples(set, {0}, {0}, sphere.V, sphere.F, options);
  options.augment.variants = 3;
  const train::PreparedSet three = train::prepare_samples(set, {0}, {0}, sphere.V, sphere.F, options);
  CHECK(three.samples_cached == 0);  // variants 2 and 3 were new
  REQUIRE(three.samples.size() == 4);
  CHECK(three.samples[1].batch.points == one.samples[1].batch.points);
  train::SampleOptions uncached = options;
  uncached.pseudo.cache_dir.clear();
  const train::PreparedSet fresh = train::prepare_samples(set, {0}, {0}, sphere.V, sphere.F, uncached);
  REQUIRE(fresh.samples.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(fresh.samples[i].batch.points == three.samples[i].batch.points);
    CHECK(fresh.samples[i].label == three.samples[i].label);
  }
  CHECK(train::prepare_samples(set, {0}, {0}, sphere.V, sphere.F, options).samples_cached == 1);
}

TEST_CASE("samples: truth labels are the pseudo-label moved onto the (augmented) true surface") {
  const test::SyntheticSet s = test::synthetic_set("truth_labels", 1, 0);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const geo::IcosphereHierarchy ico = geo::icosphere_hierarchy(3);
  const geo::Mesh& sphere = ico.levels[3];
  train::SampleOptions options = quick_samples((fs::path(s.dir) / "cache").string());
  options.augment.variants = 1;
  const train::PreparedSet pseudo = train::prepare_samples(set, {0}, {0}, sphere.V, sphere.F, options);
  options.labels = train::LabelSource::truth;
  const train::PreparedSet truth = train::prepare_samples(set, {0}, {0}, sphere.V, sphere.F, options);
  REQUIRE(truth.samples.size() == 2);
  const geo::Mesh true_surface = geo::read_mesh(set.cases[0].truth);
  const geo::SurfaceDistance d(true_surface.V, true_surface.F);
  const train::Sample& own = truth.samples[0];
  const Eigen::VectorXd on_truth = d.distances(own.frame.to_world(own.label));
  const Eigen::VectorXd pseudo_off = d.distances(own.frame.to_world(pseudo.samples[0].label));
  CHECK(on_truth.maxCoeff() < 1e-6);
  CHECK(pseudo_off.mean() > 0.05);  // the pseudo-label is a fit, not the truth (mm)
  CHECK((own.label - pseudo.samples[0].label).rowwise().norm().maxCoeff() * (1 / own.frame.scale) < 3.0);
  CHECK(truth.samples[1].batch.points == pseudo.samples[1].batch.points);  // same inputs
  CHECK(truth.samples[1].label != pseudo.samples[1].label);
}

TEST_CASE("samples: the cast base is inference's, cached with the sample, on the initial surface, closer than the ellipsoid") {
  const test::SyntheticSet s = test::synthetic_set("samples_cast", 2, 1);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const geo::IcosphereHierarchy ico = geo::icosphere_hierarchy(3);
  const geo::Mesh& sphere = ico.levels[3];
  train::SampleOptions options = quick_samples((fs::path(s.dir) / "cache").string());
  options.augment.variants = 1;
  CHECK(options.base == recon::HotStartBase::cast);  // the default
  options.base = recon::HotStartBase::ellipsoid;
  const train::PreparedSet ellipsoid = train::prepare_samples(set, {1}, {1}, sphere.V, sphere.F, options);
  options.base = recon::HotStartBase::cast;
  const train::PreparedSet p = train::prepare_samples(set, {1}, {1}, sphere.V, sphere.F, options);
  CHECK(p.samples_cached == 0);  // another key than the ellipsoid's samples
  REQUIRE(p.samples.size() == 2);
  const train::TrainingCase& c = set.cases[1];
  recon::TrainedModel tm;
  tm.points = options.input.points;
  const recon::OrganInput input = recon::make_organ_input(geo::read_label_map(c.mask), c.label, c.mask, tm.input_options());
  const geo::MatX3d base = recon::base_vertices(recon::HotStartBase::cast, sphere.V, input);
  CHECK(p.samples[0].base == base);
  CHECK_THROWS_AS(recon::base_vertices(recon::HotStartBase::cast, sphere.V, input.points), InputError);
  // On the initial surface (canonical units), and closer to it than the ellipsoid it was cast from.
  const geo::SurfaceDistance initial(input.frame.to_canonical(input.initial.mesh.V), input.initial.mesh.F);
  CHECK(initial.distances(base).maxCoeff() < 1e-9);
  CHECK(initial.distances(ellipsoid.samples[0].base).mean() > 0.01);
  // From the cache: the same base, for the own mask and the augmented variant.
  const train::PreparedSet again = train::prepare_samples(set, {1}, {1}, sphere.V, sphere.F, options);
  CHECK(again.samples_cached == 1);
  REQUIRE(again.samples.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) CHECK(again.samples[i].base == p.samples[i].base);
  CHECK(p.samples[1].base != p.samples[0].base);
}
