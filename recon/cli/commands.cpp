#include "recon/cli/commands.h"

namespace pm::cli {

int run_demo(int argc, char** argv);

const std::vector<Command>& commands() {
  static const std::vector<Command> list = {
      {"demo", "run the main job on the bundled sample (what exists so far)", run_demo},
  };
  return list;
}

}  // namespace pm::cli
