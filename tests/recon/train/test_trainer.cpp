#include <doctest/doctest.h>

#include <filesystem>

#include "common/error.h"
#include "common/file_io.h"
#include "common/parallel.h"
#include "recon/hot_start.h"
#include "recon/train/trainer.h"
#include "tests/support/synthetic_set.h"

using namespace pm;
namespace train = pm::recon::train;
namespace fs = std::filesystem;

namespace {

train::TrainOptions quick(const test::SyntheticSet& s) {
  train::TrainOptions o = train::quick_options();
  o.samples.pseudo.cache_dir = (fs::path(s.dir) / "cache").string();
  o.seed = 7;
  o.samples.seed = 7;
  return o;
}

Bytes model_bytes(const train::TrainResult& r, const train::TrainOptions& o, const std::string& path) {
  recon::save_trained_model(path, *r.model, train::trained_model_info(r, o));
  return read_file(path);
}

}  // namespace

TEST_CASE("training: the same model bytes with 1 and 2 threads; resumed runs end with the bytes of an uninterrupted one") {
  const test::SyntheticSet s = test::synthetic_set("trainer", 4, 2);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const std::string model_path = (fs::path(s.dir) / "model.pmw").string();
  train::TrainOptions o = quick(s);
  Bytes one, two;
  train::TrainResult r1;
  {
    ThreadLimit limit(1);
    r1 = train::train(set, o);
    one = model_bytes(r1, o, model_path);
  }
  {
    ThreadLimit limit(2);
    const train::TrainResult r2 = train::train(set, o);
    two = model_bytes(r2, o, model_path);
    CHECK(r2.pseudo_cached == 6);  // the first run filled the cache
  }
  CHECK(one == two);
  CHECK(r1.finished);
  CHECK(r1.train_cases == 4);
  CHECK(r1.val_cases == 2);
  CHECK(r1.train_samples == 8);  // own mask + 1 augmented variant each
  REQUIRE(r1.log.size() == 4);
  CHECK(r1.log[0].stage == 1);
  CHECK(r1.log[3].stage == 2);
  CHECK(r1.log[3].val_pseudo_mm > 0);
  CHECK(r1.log[3].val_truth_mm > 0);
  CHECK(r1.best_stage > 0);
  // The result is the best epoch by validation.
  double best = 1e300;
  for (const auto& r : r1.log) best = std::min(best, r.val_pseudo_mm);
  CHECK(r1.best_score == best);
  // Interrupted after 1 epoch (mid-stage 1), 2 (a stage boundary) and 3 (mid-stage 2), then resumed.
  for (int stop : {1, 2, 3}) {
    INFO("stopped after " << stop << " epoch(s)");
    train::TrainOptions first = o;
    first.checkpoint = (fs::path(s.dir) / "run.ckpt").string();
    first.stop_after_epochs = stop;
    const train::TrainResult partial = train::train(set, first);
    CHECK_FALSE(partial.finished);
    CHECK(partial.log.size() == static_cast<std::size_t>(stop));
    train::TrainOptions rest = o;
    rest.checkpoint = first.checkpoint;
    rest.resume = first.checkpoint;
    const train::TrainResult resumed = train::train(set, rest);
    CHECK(resumed.finished);
    CHECK(resumed.log.size() == 4);
    CHECK(model_bytes(resumed, rest, model_path) == one);
  }
  // A checkpoint resumes only its own recipe.
  train::TrainOptions other = o;
  other.seed = 8;
  other.resume = (fs::path(s.dir) / "run.ckpt").string();
  CHECK_THROWS_WITH_AS(train::train(set, other), doctest::Contains("checkpoint of another recipe"), FileError);
  // Every weight of stage 2's objective is part of the recipe (the unsquared Laplacian and the
  // squared edge length were not before session 14).
  for (double optim::ObjectiveWeights::*weight :
       {&optim::ObjectiveWeights::laplacian_norm, &optim::ObjectiveWeights::edge_length, &optim::ObjectiveWeights::edge}) {
    train::TrainOptions changed = o;
    changed.objective.weights.*weight += 0.05;
    changed.resume = other.resume;
    CHECK_THROWS_WITH_AS(train::train(set, changed), doctest::Contains("checkpoint of another recipe"), FileError);
  }
}

TEST_CASE("training: stage 1 learns (the validation distance falls), semi-amortised stage 2 alone runs") {
  const test::SyntheticSet s = test::synthetic_set("learning", 6, 2, 3);
  const train::TrainingSet set = train::read_training_set(s.csv);
  train::TrainOptions o = quick(s);
  o.supervision = train::Supervision::full;
  o.samples.base = recon::HotStartBase::sphere;  // the network must learn the whole shape
  o.epochs_stage1 = 25;
  o.lr_stage1 = 3e-3;
  const train::TrainResult full = train::train(set, o);
  REQUIRE(full.log.size() == 25);
  MESSAGE("val distance to the pseudo-labels: epoch 1 " << full.log.front().val_pseudo_mm << " mm, best "
          << full.best_score << " mm (epoch " << full.best_epoch << "), train loss " << full.log.front().train_loss
          << " -> " << full.log.back().train_loss);
  CHECK(full.log.back().train_loss < 0.5 * full.log.front().train_loss);
  CHECK(full.best_score < 0.5 * full.log.front().val_pseudo_mm);
  o.supervision = train::Supervision::semi;
  o.epochs_stage2 = 3;
  const train::TrainResult semi = train::train(set, o);
  REQUIRE(semi.log.size() == 3);
  CHECK(semi.log[0].stage == 2);
}

TEST_CASE("training: bad recipes are refused") {
  const test::SyntheticSet s = test::synthetic_set("refused", 0, 2);
  const train::TrainingSet set = train::read_training_set(s.csv);
  train::TrainOptions o = quick(s);
  CHECK_THROWS_WITH_AS(train::train(set, o), doctest::Contains("no training cases"), InputError);
  o.batch = 0;
  CHECK_THROWS_AS(train::train(set, o), InputError);
  CHECK_THROWS_AS(train::parse_supervision("half"), InputError);
  CHECK(train::parse_supervision("two-stage") == train::Supervision::two_stage);
}
