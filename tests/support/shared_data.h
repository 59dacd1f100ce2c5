// Where the tests find the real third-party data, and how a test case that needs it is declared:
//
//   TEST_CASE("the real bladder ..." * pm::test::needs_shared_data()) { ... shared_data("real/...") ... }
//
// The folder is configured once by CMake (PELVIMESH_SHARED_DATA_DIR, by default ../shared/data
// beside the source tree) and overridden at run time by the environment variable
// PELVIMESH_SHARED_DATA. It counts as present when it holds real/. When it is absent, every case
// declared so is skipped (doctest's skip decorator, counted in each binary's "skipped" summary),
// and the binary says once on stderr which folder is missing and how many cases it skips. The
// cases are in the doctest suite "shared_data": ctest runs them as their own entries
// (<folder>_shared_data, tests/CMakeLists.txt), reported as skipped when the folder is absent.
// Nothing of that folder is ever copied into the project: tests read it in place.
#pragma once

#include <doctest/doctest.h>

#include <string>

namespace pm::test {

// The shared data folder (environment variable first, then the configured path).
const std::string& shared_data_dir();
bool have_shared_data();

// <shared data folder>/<relative>, e.g. shared_data("real/meshes/hra_male_bladder.stl").
std::string shared_data(const std::string& relative);

// The decorator: puts the case in the suite "shared_data" and skips it when the folder is absent.
struct NeedsSharedData {
  void fill(doctest::detail::TestCase& test_case) const;
};
NeedsSharedData needs_shared_data();

// Called by the test main before the run: one line on stderr when cases are skipped.
void report_shared_data(const char* program);

}  // namespace pm::test
