// pelvimesh_fuzz_seeds DIR: writes the generated seed corpus of every fuzz target (seeds.h).
#include <cstdio>
#include <exception>

#include "tests/fuzz/seeds.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: pelvimesh_fuzz_seeds DIR\n");
    return 2;
  }
  try {
    std::printf("%d seeds in %s\n", pm::fuzz::write_seeds(argv[1]), argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pelvimesh_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
