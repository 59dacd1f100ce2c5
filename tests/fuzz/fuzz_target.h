// Fuzz targets: one function per reader of untrusted bytes, run by libFuzzer (tests/fuzz/
// CMakeLists.txt, `bash .ci/setup fuzz`) and, over the generated seeds and the kept crashers, by
// the normal test suite (test_fuzz_regressions.cpp).
//
// A target feeds the bytes to a reader, then checks what it returned (invariants, round trips).
// It returns whether the bytes were accepted; bad input refused with pm::InputError is the
// expected outcome for most inputs. Anything else escaping (InternalError: a broken invariant,
// std::bad_alloc, any other exception) or a sanitizer report is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pm::fuzz {

using TargetFn = bool (*)(const std::uint8_t* data, std::size_t size);

struct Target {
  std::string name;  // also the folder of its seeds and kept crashers
  TargetFn run;
};

// Every target linked into this program, sorted by name.
std::vector<Target> targets();
const Target* find_target(const std::string& name);

bool register_target(const char* name, TargetFn fn);

// Throws InternalError("fuzz check failed: <what>") when `ok` is false.
void require(bool ok, const char* what);

}  // namespace pm::fuzz

#define PELVIMESH_FUZZ_TARGET(name)                                                                  \
  static bool pelvimesh_fuzz_##name(const std::uint8_t* data, std::size_t size);                     \
  [[maybe_unused]] static const bool pelvimesh_fuzz_registered_##name =                              \
      ::pm::fuzz::register_target(#name, pelvimesh_fuzz_##name);                                     \
  static bool pelvimesh_fuzz_##name(const std::uint8_t* data, std::size_t size)
