#include <doctest/doctest.h>

#include <filesystem>

#include "common/file_io.h"
#include "common/json.h"
#include "recon/hot_start.h"
#include "tests/support/synthetic_set.h"
#include "tests/support/run.h"

using namespace pm;
namespace fs = std::filesystem;

TEST_CASE("pelvimesh train --quick: a loadable model, log, summary; outputs refused unless --force") {
  const test::SyntheticSet s = test::synthetic_set("cli", 4, 2);
  const std::string model = (fs::path(s.dir) / "model.pmw").string();
  const std::string log = (fs::path(s.dir) / "train.csv").string();
  const std::string json = (fs::path(s.dir) / "summary.json").string();
  const std::string args = "train '" + s.csv + "' --quick --seed 3 -o '" + model + "' --log '" + log + "' --json '" + json + "'";
  const test::RunResult r = test::run_cli(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());  // not a terminal: no progress lines
  recon::TrainedModel tm = recon::load_trained_model(model);
  CHECK(tm.organs == std::vector<std::string>{"round", "long"});
  CHECK(tm.provenance.find("--quick --seed 3") != std::string::npos);
  CHECK(tm.points == 256);
  const Json summary = Json::read(json);
  CHECK(summary.at("train_cases").as_int() == 4);
  CHECK(summary.at("val_cases").as_int() == 2);
  CHECK(summary.at("best_stage").as_int() >= 1);
  const Bytes csv = read_file(log);
  CHECK(std::string(csv.begin(), csv.end()).rfind("stage,epoch,train_loss", 0) == 0);
  CHECK(fs::exists(model + ".ckpt"));
  // The cache was filled beside the manifest: a second run reuses it and gives the same model.
  CHECK(fs::exists(fs::path(s.dir) / "pseudo_labels"));
  const Bytes first = read_file(model);
  const test::RunResult again = test::run_cli(args);
  CHECK(again.exit_code == 1);
  CHECK(again.err.find("already exists") != std::string::npos);
  const test::RunResult forced = test::run_cli(args + " --force --threads 1");
  INFO(forced.err);
  REQUIRE(forced.exit_code == 0);
  const Json second = Json::read(json);
  CHECK(second.at("pseudo_labels_cached").as_int() == 6);
  CHECK(read_file(model) == first);  // the same bytes with 1 thread
  // --pseudo-labels-only stops after the cache.
  const test::RunResult only = test::run_cli("train '" + s.csv + "' --quick --pseudo-labels-only");
  CHECK(only.exit_code == 0);
  CHECK(only.out.find("6 organs (0 fitted, 6 from the cache") != std::string::npos);
}

TEST_CASE("pelvimesh train: bad input and usage errors") {
  const test::SyntheticSet s = test::synthetic_set("cli_bad", 2, 0);
  const std::string bad = (fs::path(s.dir) / "bad.csv").string();
  write_file_atomic(bad, "mask,label,organ\ncase0.nii.gz,1,round\ncase1.nii.gz,two,long\n");
  const std::string out = (fs::path(s.dir) / "m.pmw").string();
  const test::RunResult r = test::run_cli("train '" + bad + "' --quick -o '" + out + "'");
  CHECK(r.exit_code == 1);
  CHECK(r.err.find(bad + ": line 3: label 'two' is not a positive integer") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
  CHECK(test::run_cli("train '" + s.csv + "' --quick").exit_code == 2);  // no -o
  CHECK(test::run_cli("train '" + s.csv + "' --quick -o '" + out + "' --conv fft").exit_code == 2);
  CHECK(test::run_cli("train '" + s.csv + "' --quick -o '" + out + "' --supervision half").exit_code == 2);
  CHECK(test::run_cli("train '" + s.csv + "' --quick -o '" + (fs::path(s.dir) / "m.txt").string() + "'").exit_code == 2);
  const test::RunResult missing = test::run_cli("train '" + s.csv + "' --quick -o '" + out + "' --resume '" + s.dir + "/none.ckpt'");
  CHECK(missing.exit_code == 1);
  CHECK(missing.err.find("no such checkpoint") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
  const test::RunResult help = test::run_cli("train --help");
  CHECK(help.exit_code == 0);
  // Defaults that depend on --quick are stated by the help text, not by the "not given" marker.
  CHECK(help.out.find("default: -1") == std::string::npos);
  CHECK(help.out.find("epochs of stage 1 (default 60; --quick 2) (>= 0)") != std::string::npos);
}
