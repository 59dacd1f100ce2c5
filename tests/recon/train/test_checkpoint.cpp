#include <doctest/doctest.h>

#include <filesystem>

#include "common/error.h"
#include "common/file_io.h"
#include "common/rng.h"
#include "recon/train/checkpoint.h"

using namespace pm;
namespace train = pm::recon::train;
namespace fs = std::filesystem;

TEST_CASE("checkpoint: a bit-exact round trip; another architecture or a damaged file fails naming it") {
  const std::string path = (fs::temp_directory_path() / "pelvimesh_checkpoint_test.ckpt").string();
  const std::vector<std::string> names = {"a.weight", "b.bias"};
  train::Checkpoint c;
  c.recipe_key = "0123456789abcdef";
  c.stage_index = 1;
  c.epochs_done = 3;
  c.adam_steps = 42;
  Rng rng(2);
  auto random = [&](int r, int k) {
    ad::Matrix<float> m(r, k);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.normal());
    return m;
  };
  for (int k = 0; k < 2; ++k) {
    c.weights.push_back(random(3, 2 + k));
    c.adam_m.push_back(random(3, 2 + k));
    c.adam_v.push_back(random(3, 2 + k));
    c.best.push_back(random(3, 2 + k));
  }
  c.best_score = 1.0 / 3.0;
  c.best_stage = 2;
  c.best_epoch = 1;
  train::EpochRecord r;
  r.stage = 2;
  r.epoch = 1;
  r.train_loss = 0.1234567890123;
  r.val_pseudo_mm = 1.0 / 3.0;
  r.best = true;
  c.log = {r};
  train::save_checkpoint(path, names, c);
  const train::Checkpoint back = train::load_checkpoint(path, names);
  CHECK(back.recipe_key == c.recipe_key);
  CHECK(back.stage_index == 1);
  CHECK(back.epochs_done == 3);
  CHECK(back.adam_steps == 42);
  CHECK(back.weights == c.weights);
  CHECK(back.adam_m == c.adam_m);
  CHECK(back.adam_v == c.adam_v);
  CHECK(back.best == c.best);
  CHECK(back.best_score == c.best_score);
  REQUIRE(back.log.size() == 1);
  CHECK(back.log[0].train_loss == r.train_loss);
  CHECK(back.log[0].val_pseudo_mm == r.val_pseudo_mm);
  CHECK(back.log[0].best);
  CHECK_THROWS_WITH_AS(train::load_checkpoint(path, {"a.weight", "c.bias"}), doctest::Contains("another architecture"), FileError);
  CHECK_THROWS_WITH_AS(train::load_checkpoint(path, {"a.weight"}), doctest::Contains("extra tensors"), FileError);
  // Without a best yet.
  c.best.clear();
  train::save_checkpoint(path, names, c);
  CHECK(train::load_checkpoint(path, names).best.empty());
  Bytes bytes = read_file(path);
  bytes[bytes.size() / 2] ^= 1;
  write_file_atomic(path, bytes);
  CHECK_THROWS_WITH_AS(train::load_checkpoint(path, names), doctest::Contains(path.c_str()), FileError);
  fs::remove(path);
}
