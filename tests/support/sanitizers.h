// Whole-pipeline test cases that the sanitizer build leaves to the release suite:
//
//   TEST_CASE("pelvimesh demo: ..." * pm::test::not_under_sanitizers()) { ... }
//
// Under AddressSanitizer + UBSan (PELVIMESH_SANITIZE, .ci/setup sanitize) a case runs 2-3 times
// slower; the few cases declared so each take tens of seconds in a release build and drive
// library code that other, smaller cases already run under the sanitizers (the demo runs every
// method the recon cases test one by one; the CLI's evaluate repeats the evaluation runner's
// case). The sanitizer build skips them (doctest's skip decorator, counted in the binary's
// "skipped" summary) and says so once on stderr; the release build runs them as any other case.
#pragma once

#include <doctest/doctest.h>

namespace pm::test {

bool sanitized_build();

struct NotUnderSanitizers {
  void fill(doctest::detail::TestCase& test_case) const;
};
NotUnderSanitizers not_under_sanitizers();

// Called by the test main before the run: one line on stderr when cases are skipped.
void report_sanitizer_skips(const char* program);

}  // namespace pm::test
