// The CLI conventions every subcommand shares: --help, --version, exit codes, one-line errors.
#include <doctest/doctest.h>

#include <algorithm>

#include "recon/cli/args.h"
#include "recon/cli/commands.h"
#include "recon/fit.h"
#include "tests/support/run.h"

using pm::test::run_cli;

TEST_CASE("pelvimesh --version and --help") {
  auto v = run_cli("--version");
  CHECK(v.exit_code == 0);
  CHECK(v.out.rfind("pelvimesh ", 0) == 0);
  auto h = run_cli("--help");
  CHECK(h.exit_code == 0);
  for (const auto& c : pm::cli::commands()) CHECK(h.out.find(c.name) != std::string::npos);
  CHECK(run_cli("").exit_code == 2);
}

TEST_CASE("every subcommand has --help, and rejects unknown options with exit code 2 and one line") {
  for (const auto& c : pm::cli::commands()) {
    CAPTURE(c.name);
    auto h = run_cli(std::string(c.name) + " --help");
    CHECK(h.exit_code == 0);
    CHECK(h.out.find("usage: pelvimesh " + std::string(c.name)) == 0);
    auto bad = run_cli(std::string(c.name) + " --no-such-option");
    CHECK(bad.exit_code == 2);
    CHECK(bad.err.find("unknown option --no-such-option") != std::string::npos);
    CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
  }
  auto unknown = run_cli("frobnicate");
  CHECK(unknown.exit_code == 2);
  CHECK(unknown.err.find("unknown command 'frobnicate'") != std::string::npos);
}

TEST_CASE("fit --help states the default objective, as the defaults are") {
  const auto h = run_cli("fit --help");
  REQUIRE(h.exit_code == 0);
  const pm::optim::ObjectiveWeights w = pm::recon::FitOptions{}.objective.weights;
  using pm::cli::number_text;
  // The default's terms (docs/fidelity.md), each with its weight; the paper's Laplacian and normal
  // terms are off.
  REQUIRE(w.laplacian == 0.0);
  REQUIRE(w.normal == 0.0);
  CHECK(h.out.find("chamfer + " + number_text(w.edge) + " edge + " + number_text(w.laplacian_norm) + " |Laplacian| + " +
                   number_text(w.normal_consistency) + " normal consistency\n") != std::string::npos);
  const auto at = h.out.find("--laplacian-norm-weight W");
  REQUIRE(at != std::string::npos);
  // "(default: 0.1; >= 0)": the default, then the range the option accepts.
  CHECK(h.out.find("(default: " + number_text(w.laplacian_norm) + "; >= 0)", at) < h.out.find("--", at + 3));
}

TEST_CASE("every subcommand takes --threads N and writes its summary with --json FILE (tetra: --quality FILE)") {
  for (const auto& c : pm::cli::commands()) {
    CAPTURE(c.name);
    const auto h = run_cli(std::string(c.name) + " --help");
    CHECK(h.out.find("--threads N") != std::string::npos);
    CHECK(h.out.find(std::string(c.name) == "tetra" ? "--quality FILE" : "--json FILE") != std::string::npos);
  }
}
