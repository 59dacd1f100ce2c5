// The main of every test binary: doctest's, after saying which cases are skipped (shared data
// absent; whole-pipeline cases in the sanitizer build).
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include "tests/support/sanitizers.h"
#include "tests/support/shared_data.h"

int main(int argc, char** argv) {
  pm::test::report_shared_data(argv[0]);
  pm::test::report_sanitizer_skips(argv[0]);
  return doctest::Context(argc, argv).run();
}
