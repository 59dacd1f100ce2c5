#include "recon/cli/commands.h"

namespace pm::cli {

int run_info(int argc, char** argv);
int run_surface(int argc, char** argv);
int run_fit(int argc, char** argv);
int run_reconstruct(int argc, char** argv);
int run_tetra(int argc, char** argv);
int run_demo(int argc, char** argv);
int run_phantom(int argc, char** argv);
int run_rasterize(int argc, char** argv);
int run_train(int argc, char** argv);

const std::vector<Command>& commands() {
  static const std::vector<Command> list = {
      {"info", "describe a NIfTI label map or a surface mesh", run_info},
      {"surface", "classic surface of one organ: marching cubes, slice interpolation, smoothing", run_surface},
      {"phantom", "generate a synthetic pelvic MRI cohort: label maps, true surfaces, split", run_phantom},
      {"rasterize", "turn closed meshes into an MRI-like label map (partial volume)", run_rasterize},
      {"fit", "cold-start reconstruction: deform a sphere template onto each organ", run_fit},
      {"train", "pseudo-labels and two-stage training of the hot-start network", run_train},
      {"reconstruct", "the main job: hybrid reconstruction of a patient's organs (network hot start + refinement)",
       run_reconstruct},
      {"tetra", "fill closed organ surfaces with tetrahedra (Gmsh) and report element quality", run_tetra},
      {"demo", "the main job on a generated phantom (or --input MASK): every method, checked, against the truth", run_demo},
  };
  return list;
}

}  // namespace pm::cli
