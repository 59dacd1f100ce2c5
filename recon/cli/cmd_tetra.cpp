// pelvimesh tetra: closed organ surfaces -> one tetrahedral FE model (Gmsh, METHOD.md §6), with
// the element quality of paper Table 3 (SICN, SIGE, gamma).
#include <chrono>
#include <filesystem>
#include <iostream>

#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "recon/cli/args.h"
#include "recon/cli/limit_args.h"
#include "recon/cli/outputs.h"
#include "recon/tetra/tet_io.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"

namespace pm::cli {

namespace {

tetra::TetAlgorithm parse_algorithm(const std::string& s) {
  if (s == "delaunay") return tetra::TetAlgorithm::delaunay;
  if (s == "hxt") return tetra::TetAlgorithm::hxt;
  throw UsageError("--algorithm: expected delaunay or hxt, got '" + s + "'");
}

tetra::MshVersion parse_msh_version(const std::string& s) {
  if (s == "4.1") return tetra::MshVersion::v41;
  if (s == "2.2") return tetra::MshVersion::v22;
  throw UsageError("--msh-version: expected 4.1 or 2.2, got '" + s + "'");
}

tetra::SurfacePrepMethod parse_surface_prep(const std::string& s) {
  if (s == "remesh") return tetra::SurfacePrepMethod::remesh;
  if (s == "relax") return tetra::SurfacePrepMethod::relax;
  throw UsageError("--surface-prep: expected remesh or relax, got '" + s + "'");
}

}  // namespace

int run_tetra(int argc, char** argv) {
  return run_guarded("tetra", [&] {
    std::vector<std::string> inputs;
    const tetra::TetraOptions defaults;  // the library's (recon/tetra/tet_mesh.h, tet_io.h)
    std::string output, quality_path;
    std::string algorithm = defaults.algorithm == tetra::TetAlgorithm::delaunay ? "delaunay" : "hxt";
    std::string msh_version = tetra::TetWriteOptions{}.msh_version == tetra::MshVersion::v41 ? "4.1" : "2.2";
    std::string surface_prep = defaults.surface_prep.method == tetra::SurfacePrepMethod::remesh ? "remesh" : "relax";
    double size = defaults.element_size, threshold = defaults.optimize_threshold,
           shape_tolerance = defaults.surface_prep.max_hausdorff,
           remesh_length = defaults.surface_prep.remesh.target_edge_length;
    int passes = defaults.extra_passes, threads = 0;
    Limits limits;
    bool force = false, verbose = false, no_surface_prep = false, no_improve = false, gmsh_optimize = false;
    ArgParser args("tetra",
                   "Fills one or several closed organ surfaces (world mm) with tetrahedra (Gmsh Delaunay or HXT\n"
                   "3D, default optimiser), one named volume per surface (named after the file), after checking\n"
                   "each surface (closed, manifold, outward, no self-intersection) and that they do not intersect\n"
                   "each other. Reports SICN, SIGE and gamma (lowest element, mean of the 10 worst).");
    args.positional("SURFACE", "closed surface (.stl, .obj, .ply, .off, .vtk)", &inputs, 1, -1);
    args.option("output", 'o', "MODEL", "tetrahedral model (.msh, .vtk legacy, .inp Abaqus)", &output);
    args.option("size", 0, "MM", "target element size in mm (0: from the surface triangles)", &size,
                Range::at_least(0));
    args.option("algorithm", 0, "NAME", "delaunay or hxt", &algorithm);
    args.option("msh-version", 0, "V", "4.1 or 2.2 (for .msh output)", &msh_version);
    args.flag("gmsh-optimize", "run Gmsh's own optimiser too (always on with --no-improve)", &gmsh_optimize);
    args.option("optimize-threshold", 0, "Q", "Gmsh's optimiser works on tets with gamma below Q", &threshold,
                Range::between(0, 1));
    args.option("passes", 0, "N", "extra Gmsh optimiser + Relocate3D passes", &passes, Range::between(0, 100));
    args.option("quality", 0, "FILE", "write the element quality report as JSON", &quality_path);
    args.option("surface-prep", 0, "METHOD",
                "remesh (isotropic remeshing onto the surface) or relax (flips + tangential relaxation)", &surface_prep);
    args.option("remesh-length", 0, "MM", "target edge length of the remeshing (0: keeps the vertex count)", &remesh_length,
                Range::at_least(0));
    args.option("shape-tolerance", 0, "MM", "largest Hausdorff distance of the prepared surface to the input "
                "(beyond it the input is meshed as given)", &shape_tolerance, Range::positive());
    args.flag("no-surface-prep", "mesh the surfaces as given (no remeshing / relaxation first)", &no_surface_prep);
    args.flag("no-improve", "keep Gmsh's tets (no flips / smoothing / node insertion afterwards)", &no_improve);
    args.option("threads", 0, "N", "worker threads of pelvimesh's own steps (0: all cores; Gmsh meshes on one thread)", &threads,
                Range::at_least(0));
    limit_options(args, limits, {LimitKind::elements});
    args.flag("verbose", "show Gmsh's own console output", &verbose);
    args.flag("force", "replace existing output files", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (output.empty()) throw UsageError("missing -o MODEL");
    tetra::TetraOptions options;
    options.algorithm = parse_algorithm(algorithm);
    options.element_size = size;
    options.verbose = verbose;
    options.optimize_threshold = threshold;
    options.gmsh_optimize = gmsh_optimize;
    options.extra_passes = passes;
    options.prepare_surfaces = !no_surface_prep;
    options.surface_prep.method = parse_surface_prep(surface_prep);
    options.surface_prep.max_hausdorff = shape_tolerance;
    options.surface_prep.remesh.target_edge_length = remesh_length;
    options.improve = !no_improve;
    options.max_elements = limits.elements;
    tetra::TetWriteOptions write_options;
    write_options.msh_version = parse_msh_version(msh_version);
    OutputSet outputs(overwrite_if(force), inputs);
    tet_output(outputs, output, "-o");
    json_output(outputs, quality_path, "--quality");
    ThreadLimit limit(threads);

    std::vector<geo::Mesh> surfaces;
    for (const auto& path : inputs) {
      note_activity("reading " + path);
      surfaces.push_back(geo::read_mesh(path));
      options.names.push_back(std::filesystem::path(path).stem().string());
    }
    tetra::check_surfaces_for_meshing(surfaces, inputs);  // errors name the files
    const auto t0 = std::chrono::steady_clock::now();
    tetra::TetraLog log;
    note_activity("meshing with tetrahedra");
    const tetra::TetMesh mesh = tetra::tetrahedralize(surfaces, options, &log);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const tetra::QualityReport report = tetra::quality_report(mesh);
    outputs.write_with(output, [&](const std::string& tmp) { tetra::write_tet_mesh(tmp, mesh, write_options); });
    Json j = tetra::to_json(report);
    Json in = Json::array();
    for (const auto& p : inputs) in.push_back(p);
    j["inputs"] = in;
    j["output"] = output;
    j["algorithm"] = algorithm;
    j["size_mm"] = size;
    j["seconds"] = seconds;
    j["improvement"] = tetra::to_json(log);
    write_json(outputs, quality_path, j);
    outputs.commit();
    std::cout << output << ": " << report.num_nodes << " nodes, " << report.num_tets << " tets, "
              << surfaces.size() << " volume(s) in " << seconds << " s | SICN min " << report.sicn.min
              << ", mean of 10 worst " << report.sicn.mean_worst10 << " | SIGE min " << report.sige.min
              << " | gamma min " << report.gamma.min << " | " << report.inverted << " inverted\n";
    return 0;
  });
}

}  // namespace pm::cli
