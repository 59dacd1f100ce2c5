// The CLI conventions every subcommand shares: --help, --version, exit codes, one-line errors.
#include <doctest/doctest.h>

#include <algorithm>

#include "recon/cli/commands.h"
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
