#include <iostream>

#include "recon/cli/args.h"

namespace pm::cli {

int run_demo(int argc, char** argv) {
  return run_guarded("demo", [&] {
    ArgParser args("demo", "Runs the main job on embedded defaults.");
    if (!args.parse(argc, argv, 2)) return 0;
    std::cout << "pelvimesh demo: the pipeline is being built; see README.md\n";
    return 0;
  });
}

}  // namespace pm::cli
