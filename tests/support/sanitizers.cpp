#include "tests/support/sanitizers.h"

#include <cstdio>
#include <filesystem>
#include <string>

namespace pm::test {

namespace {

int& cases_skipped() {
  static int count = 0;  // incremented during static initialisation, as the cases register
  return count;
}

}  // namespace

bool sanitized_build() {
#ifdef PELVIMESH_SANITIZED
  return true;
#else
  return false;
#endif
}

void NotUnderSanitizers::fill(doctest::detail::TestCase& test_case) const {
  test_case.m_skip = test_case.m_skip || sanitized_build();
}

NotUnderSanitizers not_under_sanitizers() {
  if (sanitized_build()) ++cases_skipped();
  return {};
}

void report_sanitizer_skips(const char* program) {
  if (cases_skipped() == 0) return;
  const std::string name = std::filesystem::path(program).filename().string();
  std::fprintf(stderr, "%s: sanitizer build: skipping the %d whole-pipeline test case(s) the release suite runs\n",
               name.c_str(), cases_skipped());
}

}  // namespace pm::test
