// Reconstructs one organ of a label map through the C++ API, as a program embedding pelvimesh
// would: the bundled (or given) model's hot start, 100 refinement steps, an FE-ready surface.
// It links pelvimesh::recon only (no Gmsh, no phantom code).
//
// Usage: example_reconstruct_organ LABELS.nii.gz LABEL NAME OUT.stl [MODEL]
//   NAME  the organ (bladder, uterus, rectum; any other name uses the model's organ-agnostic slot)
// Prints one line about the result; exit 0 when it is FE-ready, 1 otherwise or on bad input.
#include <cstdio>
#include <exception>
#include <string>

#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "recon/model_location.h"
#include "recon/reconstruct.h"

using namespace pm;

int main(int argc, char** argv) {
  if (argc < 5 || argc > 6) {
    std::fprintf(stderr, "usage: %s LABELS.nii.gz LABEL NAME OUT.stl [MODEL]\n", argv[0]);
    return 2;
  }
  try {
    const geo::LabelMap labels = geo::read_label_map(argv[1]);
    recon::TrainedModel model = recon::load_trained_model(recon::find_model(argc == 6 ? argv[5] : ""));
    const recon::Reconstruction result =
        recon::reconstruct(labels, {{argv[3], std::stoi(argv[2])}}, model, recon::ReconstructOptions{}, argv[1]);
    const recon::OrganReconstruction& organ = result.organs.front();
    geo::write_mesh(argv[4], organ.fit.mesh);
    std::printf("%s: %d vertices, %d refinement steps, %s (model %s)\n", argv[4], static_cast<int>(organ.fit.mesh.V.rows()),
                organ.fit.iterations, organ.report.fe_ready() ? "FE-ready" : "NOT FE-ready", model.checksum.c_str());
    return organ.report.fe_ready() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
