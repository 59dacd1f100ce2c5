// `pelvimesh evaluate` as a user runs it: a phantom cohort's test split, --quick, a tiny untrained
// model for the network rows (the pipeline is checked, not the model's quality).
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/file_io.h"
#include "recon/hot_start.h"
#include "tests/support/run.h"
#include "tests/support/sanitizers.h"
#include "tests/support/xml.h"
#include "tests/support/untrained_model.h"

namespace fs = std::filesystem;
using namespace pm;
using pm::test::run_cli;

namespace {

std::string read_text(const fs::path& p) {
  const Bytes b = read_file(p.string());
  return std::string(b.begin(), b.end());
}

int count_lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

void write_tiny_model(const std::string& path) {
  pm::test::write_untrained_model(path, {.template_level = 3, .points = 400, .seed = 3, .name = "tiny-untrained"});
}

}  // namespace

TEST_CASE("pelvimesh evaluate --quick: every table and figure, resumable, bad input refused" * pm::test::not_under_sanitizers()) {
  const fs::path root = fs::temp_directory_path() / ("pelvimesh_test_cli_evaluate_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path cohort = root / "cohort", out = root / "eval", model = root / "tiny.pmw";
  REQUIRE(run_cli("phantom --subjects 5 --seed 2 -o " + cohort.string()).exit_code == 0);  // 1 test subject
  write_tiny_model(model.string());
  const std::string m = model.string();
  const std::string command = "evaluate " + cohort.string() + " --out-dir " + out.string() + " --quick --model " + m +
                              " --ablation 1dconv=" + m + ",full=" + m + ",semi=" + m;
  const auto r = run_cli(command);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("39 rows (39 computed, 0 cached, 0 failed)") != std::string::npos);  // 3 organs x 13 methods
  for (const char* f : {"tables.md", "cases.csv", "summary.json", "fig6_dsc.svg", "fig6_distance.svg", "box_distance.svg",
                        "box_native_dsc.svg"})
    CHECK(fs::exists(out / f));
  const std::string tables = read_text(out / "tables.md");
  for (const char* heading : {"## Table 1", "### bladder: fidelity", "### rectum: quality", "## Table 2", "paper: GeoConv",
                              "## Table 3", "### Mean of 10 worst elements", "paper: Humphrey", "## Fig. 5",
                              "two-stage (network)", "## Fig. 6", "| hybrid |", "paired t-test against **hybrid**"})
    CHECK_MESSAGE(tables.find(heading) != std::string::npos, heading);
  CHECK(tables.find("Not run") == std::string::npos);
  const std::string csv = read_text(out / "cases.csv");
  CHECK(count_lines(csv) == 1 + 39);
  // Fig. 6: a mean line per organ and start (cold, hot).
  const test::XmlElement fig = test::parse_xml(read_text(out / "fig6_dsc.svg"));
  CHECK(fig.find_all("polyline").size() == 6);
  CHECK(test::parse_xml(read_text(out / "box_distance.svg")).find_all("rect").size() > 10);

  // A rerun takes every row from the cache and writes the same cases.csv; --json FILE gets a copy
  // of summary.json.
  const fs::path json = root / "summary_copy.json";
  const auto again = run_cli(command + " --json " + json.string());
  CHECK(again.exit_code == 0);
  CHECK(again.out.find("39 rows (0 computed, 39 cached, 0 failed)") != std::string::npos);
  CHECK(read_text(out / "cases.csv") == csv);
  CHECK(read_text(json) == read_text(out / "summary.json"));
  // Another option recomputes only the rows it changes: --hybrid-iterations the 3 hybrid rows.
  const auto changed = run_cli(command + " --hybrid-iterations 10");
  CHECK(changed.exit_code == 0);
  CHECK(changed.out.find("39 rows (3 computed, 36 cached, 0 failed)") != std::string::npos);

  // Usage errors (exit 2) and bad input (exit 1) leave nothing behind.
  const fs::path fresh = root / "fresh";
  auto refused = [&](const std::string& args, int code) {
    const auto e = run_cli("evaluate " + args);
    CHECK_MESSAGE(e.exit_code == code, args);
    CHECK_MESSAGE(count_lines(e.err) == 1, e.err);
    CHECK_MESSAGE(!fs::exists(fresh), args);
  };
  refused(cohort.string(), 2);  // no --out-dir
  refused(cohort.string() + " --out-dir " + fresh.string() + " --placements 0", 2);
  refused(cohort.string() + " --out-dir " + fresh.string() + " --methods mc,bogus", 2);
  refused(cohort.string() + " --out-dir " + fresh.string() + " --ablation mc=" + m, 2);
  refused(cohort.string() + " --out-dir " + fresh.string() + " --split val", 1);  // 5 subjects: no val split
  refused((root / "nothing").string() + " --out-dir " + fresh.string(), 1);
  refused(cohort.string() + " --out-dir " + fresh.string() + " --model " + (root / "none.pmw").string(), 1);
  // A folder that an earlier evaluate did not write: its files are not replaced without --force.
  fs::create_directories(fresh);
  write_file_atomic((fresh / "tables.md").string(), std::string("mine\n"));
  const auto foreign = run_cli("evaluate " + cohort.string() + " --out-dir " + fresh.string() + " --quick --methods mc");
  CHECK(foreign.exit_code == 1);
  CHECK(foreign.err.find("tables.md") != std::string::npos);
  CHECK(read_text(fresh / "tables.md") == "mine\n");
  CHECK_FALSE(fs::exists(fresh / "cases.csv"));
  fs::remove_all(root);
}
