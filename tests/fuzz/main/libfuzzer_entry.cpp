// The libFuzzer entry of one target: compiled once per target with PELVIMESH_FUZZ_TARGET_NAME.
#include <cstdio>
#include <cstdlib>

#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pm::fuzz::Target* target = [] {
    const pm::fuzz::Target* t = pm::fuzz::find_target(PELVIMESH_FUZZ_TARGET_NAME);
    if (!t) {
      std::fprintf(stderr, "no fuzz target named %s\n", PELVIMESH_FUZZ_TARGET_NAME);
      std::abort();
    }
    return t;
  }();
  target->run(data, size);  // anything it throws is a finding: libFuzzer reports it and stops
  return 0;
}
