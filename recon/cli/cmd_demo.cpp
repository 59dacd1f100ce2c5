// pelvimesh demo: the main job on the bundled sample, with no arguments needed. For now it runs
// the classic surface pipelines on a real bladder mask and reports how each one agrees with the
// mask; it grows with the project into the full reconstruction.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "geometry/smoothing.h"
#include "recon/cli/args.h"
#include "recon/cli/outputs.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/organ_summary.h"

namespace pm::cli {

int run_demo(int argc, char** argv) {
  return run_guarded("demo", [&] {
    std::string input = std::string(PELVIMESH_DATA_DIR) + "/amos_0013_ct_bladder.nii.gz";
    std::string out_dir = "pelvimesh-demo";
    bool force = false;
    ArgParser args("demo",
                   "Runs the main job on embedded defaults: reads the bundled bladder mask (AMOS22 case 13,\n"
                   "CC BY 4.0), extracts its surface with marching cubes, with Taubin smoothing, with\n"
                   "shape-based slice interpolation, and reconstructs it by the cold-start template fit; checks\n"
                   "each surface and writes them as STL with a JSON summary.");
    args.option("input", 0, "MASK", "another mask to use instead of the bundled one", &input);
    args.option("out-dir", 0, "DIR", "where the outputs go", &out_dir);
    args.flag("force", "replace outputs of an earlier run", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    ensure_directory(out_dir);
    namespace fs = std::filesystem;
    struct Variant {
      const char* name;
      recon::SurfaceMethod method;
      geo::Smoother smoother;
      bool fit;  // deform the template onto the initial surface
    };
    const Variant variants[] = {
        {"marching_cubes", recon::SurfaceMethod::marching_cubes, geo::Smoother::none, false},
        {"marching_cubes_taubin", recon::SurfaceMethod::marching_cubes, geo::Smoother::taubin, false},
        {"slice_interpolation", recon::SurfaceMethod::slice_interpolation, geo::Smoother::none, false},
        {"template_fit", recon::default_fit_target, geo::Smoother::none, true},
    };
    std::vector<std::string> outputs;
    for (const auto& v : variants) outputs.push_back((fs::path(out_dir) / (std::string(v.name) + ".stl")).string());
    const std::string summary_path = (fs::path(out_dir) / "demo.json").string();
    for (const auto& o : outputs) check_output(o, {input}, force);
    check_output(summary_path, {input}, force);

    geo::NiftiInfo info;
    const geo::LabelMap labels = geo::read_label_map(input, &info);
    const auto stats = geo::label_stats(labels);
    if (stats.empty()) throw FileError(input, "the mask is empty");
    std::cout << "pelvimesh demo: " << input << "\n  " << info.dim[0] << " x " << info.dim[1] << " x " << info.dim[2]
              << " voxels, " << info.orientation << ", label " << stats[0].label << ": " << stats[0].voxels
              << " voxels, " << stats[0].volume_ml << " mL\n\n";
    std::printf("  %-24s %8s %8s %10s %10s %9s %9s\n", "surface", "vertices", "faces", "volume mL", "native DSC",
                "FE-ready", "time ms");
    Json summary = Json::object();
    summary["input"] = input;
    Json results = Json::array();
    for (std::size_t k = 0; k < std::size(variants); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      recon::InitialSurfaceOptions options;
      options.method = variants[k].method;
      const recon::InitialSurface initial = recon::initial_surface(labels, {stats[0].label}, input, options);
      const geo::Mesh mesh = variants[k].fit ? recon::fit_template(initial.mesh, {}, &initial.mask).mesh
                                             : geo::smooth(initial.mesh, variants[k].smoother);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const recon::SurfaceFacts facts = recon::surface_facts(mesh, initial.mask);
      geo::write_mesh(outputs[k], mesh);
      std::printf("  %-24s %8d %8d %10.2f %10.4f %9s %9.0f\n", variants[k].name, facts.vertices, facts.faces,
                  facts.volume_ml, facts.native_dsc, facts.report.fe_ready() ? "yes" : "no", ms);
      Json r = recon::to_json(facts);
      r["surface"] = variants[k].name;
      r["file"] = outputs[k];
      results.push_back(r);
    }
    summary["surfaces"] = results;
    write_json(summary_path, summary);
    std::cout << "\n  wrote " << out_dir << "/{marching_cubes,marching_cubes_taubin,slice_interpolation,template_fit}.stl and "
              << summary_path << "\n";
    return 0;
  });
}

}  // namespace pm::cli
