// `pelvimesh reconstruct` as a user runs it: a phantom subject's organs, outputs and JSON, the same
// bytes twice and with 1 or 2 threads; bad input answered in one line with nothing left behind.
// A small untrained model (saved by the test) stands in for the bundled one.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "common/file_io.h"
#include "common/json.h"
#include "recon/hot_start.h"
#include "tests/support/run.h"
#include "tests/support/sanitizers.h"
#include "tests/support/snapshot.h"
#include "tests/support/untrained_model.h"

namespace fs = std::filesystem;
using pm::test::run_cli;

namespace {

struct Folder {
  fs::path path;
  Folder() : path(fs::temp_directory_path() / ("pelvimesh_test_cli_reconstruct_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
    // A phantom subject and a small model.
    REQUIRE(run_cli("phantom --subjects 1 --seed 4 -o " + (path / "cohort").string()).exit_code == 0);
    pm::test::write_untrained_model(model_path(), {.template_level = 4, .points = 512, .seed = 5, .name = "test"});
  }
  ~Folder() { fs::remove_all(path); }
  std::string labels() const { return (path / "cohort/P000/labels.nii.gz").string(); }
  std::string model_path() const { return (path / "model.pmw").string(); }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_CASE("reconstruct: a patient's organs, surfaces + tets + JSON, reproducible, exit codes" * pm::test::not_under_sanitizers()) {
  Folder f;
  // --iterations 100: exactly 100 for every organ (the untrained model starts far from the data).
  const std::string common = " --labels bladder=1,uterus=2,rectum=3 --iterations 100 --model " + f.model_path();
  const auto r = run_cli("reconstruct " + f.labels() + common + " --out-dir " + (f / "out") + " --json " + (f / "s.json") +
                         " --tetra " + (f / "out/model.msh") + " --log " + (f / "log.csv") + " --threads 2");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  for (const char* organ : {"bladder", "uterus", "rectum"}) CHECK(fs::exists(f / (std::string("out/") + organ + ".stl")));
  CHECK(fs::exists(f / "out/model.msh"));
  const pm::Json j = pm::Json::read(f / "s.json");
  CHECK(j.at("fe_ready").as_bool());
  CHECK(j.at("model").at("name").as_string() == "test");
  CHECK(j.at("model").at("checksum").as_string().size() == 16);
  REQUIRE(j.at("organs").elements().size() == 3);
  for (const pm::Json& o : j.at("organs").elements()) {
    CHECK(o.at("iterations").as_int() == 100);
    CHECK(o.at("schedule").as_string() == "hot");
    CHECK(o.at("far_start_mm").as_number() == 0);
    CHECK(o.at("start_distance_mm").as_number() > 0);
    CHECK(o.at("surface").at("fe_ready").as_bool());
    CHECK(o.at("surface").at("native_dsc").as_number() > 0.95);
    CHECK(o.at("seconds").at("network").as_number() > 0);
    for (const char* part : {"input", "start_distance", "refinement", "checks"}) CHECK(o.at("seconds").at(part).as_number() > 0);
  }
  CHECK(j.at("tetra").at("tets").as_int() > 1000);
  CHECK(j.at("tetra").at("inverted").as_int() == 0);
  const pm::Bytes log = pm::read_file(f / "log.csv");
  CHECK(std::string(log.begin(), log.end()).rfind("organ,iteration,", 0) == 0);

  // Same bytes with one thread; refused without --force; --iterations 0 is the network alone.
  const auto one = run_cli("reconstruct " + f.labels() + common + " --out-dir " + (f / "one") + " --threads 1");
  REQUIRE(one.exit_code == 0);
  for (const char* organ : {"bladder", "uterus", "rectum"})
    CHECK(pm::read_file(f / (std::string("out/") + organ + ".stl")) == pm::read_file(f / (std::string("one/") + organ + ".stl")));
  const auto again = run_cli("reconstruct " + f.labels() + common + " --out-dir " + (f / "one"));
  CHECK(again.exit_code == 1);
  CHECK(lines(again.err) == 1);
  const auto alone = run_cli("reconstruct " + f.labels() + " --labels bladder=1 --model " + f.model_path() +
                             " --iterations 0 --format obj --out-dir " + (f / "alone"));
  CHECK(alone.exit_code == 0);
  CHECK(fs::exists(f / "alone/bladder.obj"));
}

TEST_CASE("reconstruct: a start far from the data gets the cold fit's iterations, unless --iterations says how many") {
  Folder f;
  const std::string common = f.labels() + " --labels bladder=1 --model " + f.model_path();
  const auto organ = [&](const std::string& extra, const std::string& name) {
    const auto r = run_cli("reconstruct " + common + extra + " --out-dir " + (f / name) + " --json " + (f / (name + ".json")));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return std::make_pair(pm::Json::read(f / (name + ".json")).at("organs").elements().at(0), r.out);
  };
  // The default threshold: one voxel of the phantom's 0.7 x 0.7 x 5 mm grid (cbrt of its volume).
  const double voxel = std::cbrt(0.6976744 * 0.6976744 * 5.0);
  const auto [d, d_out] = organ("", "default");
  CHECK(d.at("far_start_mm").as_number() == doctest::Approx(voxel).epsilon(1e-4));
  CHECK(d.at("far_start_hd95_mm").as_number() == doctest::Approx(3 * voxel).epsilon(1e-4));
  const double start = d.at("start_distance_mm").as_number();
  const double start_hd95 = d.at("start_hd95_mm").as_number();
  CHECK(start > 0);
  CHECK(start_hd95 > start);
  // Extended when either distance is past its threshold, or the short refinement ended below
  // native DSC 0.98 (then measured) or folded (its crossing face pairs reported).
  const double hot_dsc = d.at("hot_native_dsc").as_number();
  const int hot_folds = d.at("hot_folded_pairs").as_int();
  const bool far = start > voxel || start_hd95 > 3 * voxel;
  CHECK((hot_dsc > 0) == !far);
  const bool extended = far || hot_dsc < 0.98 || hot_folds > 0;
  CHECK(d.at("schedule").as_string() == (extended ? "extended" : "hot"));
  CHECK(d.at("iterations").as_int() == (!extended ? 100 : far ? 1000 : 1100));  // the hot run's 100 counted too
  const std::string by = d.at("extended_by").as_string();
  CHECK(by == (start > voxel ? "start_mean" : start_hd95 > 3 * voxel ? "start_hd95" : hot_dsc < 0.98 ? "native_dsc"
               : hot_folds > 0 ? "folded" : ""));
  // A threshold of a tenth of a voxel: this start is far.
  const auto [t, t_out] = organ(" --far-start 0.1", "tenth");
  REQUIRE(start > 0.1 * voxel);
  CHECK(t.at("far_start_mm").as_number() == doctest::Approx(0.1 * voxel).epsilon(1e-4));
  CHECK(t.at("start_distance_mm").as_number() == doctest::Approx(start));
  CHECK(t.at("schedule").as_string() == "extended");
  CHECK(t.at("iterations").as_int() == 1000);
  CHECK(t.at("extended_by").as_string() == "start_mean");
  CHECK(t_out.find("1000 iterations (extended: start_mean)") != std::string::npos);
  // The HD95's threshold alone, at a tenth of a voxel: far too.
  const auto [h, h_out] = organ(" --far-start 0 --far-start-hd95 0.1 --min-native-dsc 0", "hd95");
  CHECK(h.at("far_start_mm").as_number() == 0);
  CHECK(h.at("far_start_hd95_mm").as_number() == doctest::Approx(0.1 * voxel).epsilon(1e-4));
  CHECK(h.at("schedule").as_string() == "extended");
  CHECK(h.at("iterations").as_int() == 1000);
  CHECK(h.at("extended_by").as_string() == "start_hd95");
  // Every rule off: the short refinement alone, whatever it ends with.
  const auto [o, o_out] = organ(" --far-start 0 --far-start-hd95 0 --min-native-dsc 0 --no-extend-folded", "off");
  CHECK(o.at("schedule").as_string() == "hot");
  CHECK(o.at("iterations").as_int() == 100);
  CHECK(o.at("extended_by").as_string().empty());
  CHECK(o_out.find("100 iterations (hot)") != std::string::npos);
  CHECK(o.at("cold_fallback").is_null());  // only after an extended run below --min-native-dsc
  CHECK(t.at("cold_fallback").is_null());  // that one reached 0.98 (1000 iterations, no rerun)
  // --iterations is exact, whatever --far-start says.
  const auto [e, e_out] = organ(" --far-start 0.1 --iterations 20", "exact");
  CHECK(e.at("iterations").as_int() == 20);
  CHECK(e.at("schedule").as_string() == "hot");
  CHECK(e.at("far_start_mm").as_number() == 0);
  CHECK(e.at("far_start_hd95_mm").as_number() == 0);
  CHECK(e_out.find("20 iterations (hot)") != std::string::npos);
  const auto help = run_cli("reconstruct --help");
  CHECK(help.out.find("--far-start") != std::string::npos);
  CHECK(help.out.find("--far-start-hd95") != std::string::npos);
  CHECK(help.out.find("--no-extend-folded") != std::string::npos);
  CHECK(help.out.find("--no-cold-fallback") != std::string::npos);
  CHECK(help.out.find("default: -1") == std::string::npos);
  const auto bad = run_cli("reconstruct " + common + " --far-start -1 --out-dir " + (f / "bad"));
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("--far-start") != std::string::npos);
  CHECK_FALSE(fs::exists(f / "bad"));
}

TEST_CASE("reconstruct: bad input is one line, exit 1 or 2, and leaves nothing behind") {
  Folder f;
  pm::write_file_atomic(f / "damaged.pmw", std::string("PMWF garbage"));
  pm::write_file_atomic(f / "a_file", std::string("not a folder"));
  struct Case {
    std::string args;
    int exit_code;
    std::string names;  // what the error line must mention
  };
  const std::string model = " --model " + f.model_path();
  const std::vector<Case> cases = {
      {f.labels() + " --labels bladder=9" + model + " --out-dir " + (f / "o1"), 1, "labels.nii.gz"},
      {f.labels() + " --labels bladder=1 --model " + (f / "damaged.pmw") + " --out-dir " + (f / "o2"), 1, "damaged.pmw"},
      {f.labels() + " --labels bladder=1 --model " + (f / "missing.pmw") + " --out-dir " + (f / "o3"), 1, "missing.pmw"},
      {(f / "missing.nii.gz") + " --labels bladder=1" + model + " --out-dir " + (f / "o4"), 1, "missing.nii.gz"},
      {f.labels() + " --labels bladder=1" + model + " --out-dir " + (f / "a_file/sub"), 1, "a_file"},
      {f.labels() + " --labels bladder=1,bladder=2" + model + " --out-dir " + (f / "o5"), 2, "bladder"},
      {f.labels() + " --labels bladder=1,uterus=1" + model + " --out-dir " + (f / "o8"), 2,
       "--labels: label 1 given to 'bladder' and 'uterus'"},
      {f.labels() + " --labels bladder=1" + model + " --out-dir " + (f / "o6") + " --format xyz", 2, "--format"},
      {f.labels() + " --labels bladder=1" + model + " --out-dir " + (f / "o7") + " --iterations -3", 2, "--iterations"},
      {f.labels() + " --labels bladder=1" + model, 2, "--out-dir"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.args);
    const auto before = pm::test::snapshot(f.path.string());
    const auto r = run_cli("reconstruct " + c.args);
    CHECK(r.exit_code == c.exit_code);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find(c.names) != std::string::npos);
    CHECK(pm::test::snapshot_diff(before, pm::test::snapshot(f.path.string())) == "");
  }
}
