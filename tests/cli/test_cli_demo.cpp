// `pelvimesh demo` as a new user runs it: no input files, a generated phantom, every method
// checked against the phantom's true surfaces; and --input on a user's label map.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/file_io.h"
#include "tests/support/read_json.h"
#include "tests/support/run.h"

namespace fs = std::filesystem;
using pm::test::run_cli;

TEST_CASE("pelvimesh demo: a phantom subject, every organ by every method, FE-ready, the fit closer to the truth") {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_cli_demo_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto r = run_cli("demo --out-dir " + dir.string());
  REQUIRE(r.exit_code == 0);
  const std::vector<std::string> organs{"bladder", "uterus", "rectum"};
  const std::vector<std::string> methods{"marching_cubes", "marching_cubes_taubin", "slice_interpolation", "fit"};
  for (const auto& o : organs) CHECK(r.out.find("\n  " + o + " (mask ") != std::string::npos);
  CHECK(r.out.find("to truth mm") != std::string::npos);
  CHECK(fs::exists(dir / "phantom/P000/labels.nii.gz"));

  const auto summary = pm::test::read_json((dir / "demo.json").string());
  CHECK(summary["input"] == (dir / "phantom/P000/labels.nii.gz").string());
  REQUIRE(summary["organs"].size() == organs.size());
  for (std::size_t k = 0; k < organs.size(); ++k) {
    const auto& organ = summary["organs"][k];
    CAPTURE(organs[k]);
    CHECK(organ["organ"] == organs[k]);
    CHECK(organ["labels"] == nlohmann::json::array({static_cast<int>(k) + 1}));
    CHECK(organ["truth"] == (dir / "phantom/P000" / (organs[k] + ".stl")).string());
    REQUIRE(organ["surfaces"].size() == methods.size());
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const auto& s = organ["surfaces"][m];
      CAPTURE(methods[m]);
      CHECK(s["surface"] == methods[m]);
      CHECK(s["fe_ready"] == true);
      CHECK(s["native_dsc"].get<double>() > 0.95);
      CHECK(s["distance_to_truth"]["mean_symmetric_mm"].get<double>() > 0.0);
      CHECK(s["distance_to_truth"]["mean_symmetric_mm"].get<double>() < 1.0);  // sub-millimetre on 5 mm slices
      CHECK(fs::exists(s["file"].get<std::string>()));
    }
    CHECK(organ["surfaces"][3]["vertices"] == 2562);  // the level-4 template
    // The fit is closer to the true surface than marching cubes (docs/fit.md's fidelity table).
    CHECK(organ["surfaces"][3]["distance_to_truth"]["mean_symmetric_mm"].get<double>() <
          organ["surfaces"][0]["distance_to_truth"]["mean_symmetric_mm"].get<double>());
  }

  // A second run refuses to replace the outputs (one line, exit 1), and replaces them with --force.
  const auto again = run_cli("demo --out-dir " + dir.string());
  CHECK(again.exit_code == 1);
  CHECK(std::count(again.err.begin(), again.err.end(), '\n') == 1);

  // --input: the same label map as a user's file, one organ, one thread: no truth, the same bytes.
  const fs::path user = dir / "user";
  const auto u = run_cli("demo --input " + (dir / "phantom/P000/labels.nii.gz").string() +
                         " --labels bladder=1 --threads 1 --out-dir " + user.string());
  REQUIRE(u.exit_code == 0);
  CHECK(u.out.find("to truth") == std::string::npos);
  const auto user_summary = pm::test::read_json((user / "demo.json").string());
  REQUIRE(user_summary["organs"].size() == 1);
  CHECK(user_summary["organs"][0]["surfaces"][3].count("distance_to_truth") == 0);
  CHECK(pm::read_file((user / "bladder_fit.stl").string()) == pm::read_file((dir / "bladder_fit.stl").string()));
  CHECK(run_cli("demo --labels bladder=1 --out-dir " + user.string()).exit_code == 2);  // --labels needs --input
  fs::remove_all(dir);
}
