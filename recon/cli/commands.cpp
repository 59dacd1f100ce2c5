#include "recon/cli/commands.h"

namespace pm::cli {

int run_info(int argc, char** argv);
int run_surface(int argc, char** argv);
int run_demo(int argc, char** argv);

const std::vector<Command>& commands() {
  static const std::vector<Command> list = {
      {"info", "describe a NIfTI label map or a surface mesh", run_info},
      {"surface", "classic surface of one organ: marching cubes, slice interpolation, smoothing", run_surface},
      {"demo", "run the main job on the bundled sample", run_demo},
  };
  return list;
}

}  // namespace pm::cli
