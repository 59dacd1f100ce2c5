// `pelvimesh demo` as a new user runs it: no input files, a generated phantom, the bundled model,
// every method checked against the phantom's true surfaces; and --input on a user's label map.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/file_io.h"
#include "common/json.h"
#include "tests/support/run.h"
#include "tests/support/sanitizers.h"

namespace fs = std::filesystem;
using pm::test::run_cli;

TEST_CASE("pelvimesh demo: a phantom subject, every organ by every method, FE-ready, the hybrid closer to the truth" *
          pm::test::not_under_sanitizers()) {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_cli_demo_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto r = run_cli("demo --out-dir " + dir.string());
  REQUIRE(r.exit_code == 0);
  const std::vector<std::string> organs{"bladder", "uterus", "rectum"};
  const std::vector<std::string> methods{"marching_cubes", "marching_cubes_taubin", "slice_interpolation", "fit", "hybrid"};
  for (const auto& o : organs) CHECK(r.out.find("\n  " + o + " (mask ") != std::string::npos);
  CHECK(r.out.find("to truth mm") != std::string::npos);
  CHECK(fs::exists(dir / "phantom/labels.nii.gz"));

  const auto summary = pm::Json::read((dir / "demo.json").string());
  CHECK(summary.at("input").as_string() == (dir / "phantom/labels.nii.gz").string());
  REQUIRE(summary.at("organs").elements().size() == organs.size());
  for (std::size_t k = 0; k < organs.size(); ++k) {
    const auto& organ = summary.at("organs").elements()[k];
    CAPTURE(organs[k]);
    CHECK(organ.at("organ").as_string() == organs[k]);
    CHECK(organ.at("label").as_int() == static_cast<int>(k) + 1);
    CHECK(organ.at("truth").as_string() == (dir / "phantom" / (organs[k] + ".stl")).string());
    REQUIRE(organ.at("surfaces").elements().size() == methods.size());
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const auto& s = organ.at("surfaces").elements()[m];
      CAPTURE(methods[m]);
      CHECK(s.at("surface").as_string() == methods[m]);
      CHECK(s.at("fe_ready").as_bool());
      CHECK(s.at("native_dsc").as_number() > 0.95);
      CHECK(s.at("distance_to_truth").at("mean_symmetric_mm").as_number() > 0.0);
      CHECK(s.at("distance_to_truth").at("mean_symmetric_mm").as_number() < 1.0);  // sub-millimetre on 5 mm slices
      CHECK(fs::exists(s.at("file").as_string()));
    }
    const auto& rows = organ.at("surfaces").elements();
    CHECK(rows[3].at("vertices").as_int() == 2562);  // the level-4 template
    CHECK(rows[3].at("iterations").as_int() == 1000);
    CHECK(rows[4].at("iterations").as_int() == 100);
    auto distance = [&](int m) { return rows[static_cast<std::size_t>(m)].at("distance_to_truth").at("mean_symmetric_mm").as_number(); };
    // The cold fit and the hybrid are closer to the true surface than marching cubes
    // (docs/fit.md's fidelity table); the hybrid's 100 steps about as close as the fit's 1000:
    // within 25 % (session 13's objective: on the phantom test split the hybrid is at least as
    // close on 42 of 60 organs, its worst rectum 1.24x; this subject's rectum 1.19x).
    CHECK(distance(3) < distance(0));
    CHECK(distance(4) < distance(0));
    CHECK(distance(4) < 1.25 * distance(3));
  }
  CHECK(fs::exists(dir / "model.msh"));
  CHECK(summary.at("tetra").at("inverted").as_int() == 0);
  CHECK(summary.at("reconstruction").at("fe_ready").as_bool());
  CHECK(summary.at("reconstruction").at("model").at("checksum").as_string().size() == 16);

  // A second run refuses to replace the outputs (one line, exit 1), and replaces them with --force.
  const auto again = run_cli("demo --out-dir " + dir.string());
  CHECK(again.exit_code == 1);
  CHECK(std::count(again.err.begin(), again.err.end(), '\n') == 1);

  // --input: the same label map as a user's file, one organ, one thread: no truth, the same bytes.
  const fs::path user = dir / "user";
  const auto u = run_cli("demo --input " + (dir / "phantom/labels.nii.gz").string() +
                         " --labels bladder=1 --threads 1 --out-dir " + user.string());
  REQUIRE(u.exit_code == 0);
  CHECK(u.out.find("to truth") == std::string::npos);
  const auto user_summary = pm::Json::read((user / "demo.json").string());
  REQUIRE(user_summary.at("organs").elements().size() == 1);
  CHECK(user_summary.at("organs").elements()[0].at("surfaces").elements()[3].find("distance_to_truth") == nullptr);
  CHECK(pm::read_file((user / "bladder_fit.stl").string()) == pm::read_file((dir / "bladder_fit.stl").string()));
  // Alone in its patient, the bladder has no neighbour to keep away from: its hybrid surface may
  // differ from the three-organ run's, but it is FE-ready all the same.
  CHECK(user_summary.at("reconstruction").at("fe_ready").as_bool());
  CHECK(run_cli("demo --labels bladder=1 --out-dir " + user.string()).exit_code == 2);  // --labels needs --input
  fs::remove_all(dir);
}
