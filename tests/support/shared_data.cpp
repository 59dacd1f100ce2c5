#include "tests/support/shared_data.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace pm::test {

namespace {

int& cases_needing_data() {
  static int count = 0;  // incremented during static initialisation, as the cases register
  return count;
}

}  // namespace

const std::string& shared_data_dir() {
  static const std::string dir = [] {
    const char* env = std::getenv("PELVIMESH_SHARED_DATA");
    return std::string(env && *env ? env : PELVIMESH_SHARED_DATA_DIR);
  }();
  return dir;
}

bool have_shared_data() {
  static const bool present = std::filesystem::is_directory(std::filesystem::path(shared_data_dir()) / "real");
  return present;
}

std::string shared_data(const std::string& relative) { return shared_data_dir() + "/" + relative; }

void NeedsSharedData::fill(doctest::detail::TestCase& test_case) const {
  test_case.m_test_suite = "shared_data";
  test_case.m_skip = test_case.m_skip || !have_shared_data();
}

NeedsSharedData needs_shared_data() {
  ++cases_needing_data();
  return {};
}

void report_shared_data(const char* program) {
  if (have_shared_data() || cases_needing_data() == 0) return;
  const std::string name = std::filesystem::path(program).filename().string();
  std::fprintf(stderr,
               "%s: shared data folder %s is absent (no real/ inside; PELVIMESH_SHARED_DATA=DIR names another): "
               "skipping the %d test case(s) that need it\n",
               name.c_str(), shared_data_dir().c_str(), cases_needing_data());
}

}  // namespace pm::test
