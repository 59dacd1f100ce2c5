#include "recon/cli/commands.h"

namespace pm::cli {

int run_demo(int argc, char** argv);
int run_phantom(int argc, char** argv);
int run_rasterize(int argc, char** argv);

const std::vector<Command>& commands() {
  static const std::vector<Command> list = {
      {"demo", "run the main job on the bundled sample (what exists so far)", run_demo},
      {"phantom", "generate a synthetic pelvic MRI cohort: label maps, true surfaces, split", run_phantom},
      {"rasterize", "turn closed meshes into an MRI-like label map (partial volume)", run_rasterize},
  };
  return list;
}

}  // namespace pm::cli
