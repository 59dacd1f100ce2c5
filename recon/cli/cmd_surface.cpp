// pelvimesh surface: the classic pipeline (marching cubes, optional slice interpolation and
// smoothing) from a label map to a closed surface in world mm.
#include <iostream>

#include "common/parallel.h"

#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "geometry/smoothing.h"
#include "recon/cli/args.h"
#include "recon/cli/label_args.h"
#include "recon/cli/limit_args.h"
#include "recon/cli/outputs.h"
#include "recon/initial_surface.h"
#include "recon/organ_summary.h"

namespace pm::cli {

namespace {

geo::Smoother parse_smoother(const std::string& s) {
  if (s == "none") return geo::Smoother::none;
  if (s == "laplacian") return geo::Smoother::laplacian;
  if (s == "taubin") return geo::Smoother::taubin;
  if (s == "hc") return geo::Smoother::hc;
  if (s == "windowed-sinc") return geo::Smoother::windowed_sinc;
  throw UsageError("--smooth: expected none, laplacian, taubin, hc or windowed-sinc, got '" + s + "'");
}

}  // namespace

int run_surface(int argc, char** argv) {
  return run_guarded("surface", [&] {
    std::vector<std::string> inputs;
    std::string label, output, json_path, smooth = "none";
    bool interpolate = false, strict = false, force = false;
    int factor = 0, threads = 0;
    Limits limits;
    const geo::LaplacianSmoothOptions laplacian;  // the smoothers' defaults (geometry/smoothing.h)
    const geo::TaubinSmoothOptions taubin;
    const geo::HcSmoothOptions hc;
    const geo::WindowedSincOptions sinc;
    ArgParser args("surface",
                   "Extracts a closed surface (world mm) of one organ from a label map: largest component,\n"
                   "cavities filled, marching cubes on the voxels or on the shape-based interpolation of the\n"
                   "slices, then optional smoothing (Laplacian " + number_text(laplacian.lambda) + " x " +
                       std::to_string(laplacian.iterations) + ", Taubin " + number_text(taubin.lambda) + "/" +
                       number_text(taubin.mu) + " x " + std::to_string(taubin.iterations) + ", HC " +
                       number_text(hc.alpha) + "/" + number_text(hc.beta) + " x " + std::to_string(hc.iterations) + ",\n"
                       "windowed sinc " + std::to_string(sinc.iterations) + " iterations, pass band " + number_text(sinc.pass_band) +
                       ": 3D Slicer's default).");
    args.positional("MASK", "label map or binary mask (.nii / .nii.gz)", &inputs);
    args.option("label", 0, "N[,M...]", "label(s) of the organ; default: the only label present", &label);
    args.option("smooth", 0, "METHOD", "none, laplacian, taubin, hc or windowed-sinc", &smooth);
    args.flag("interpolate", "marching cubes on the signed distance interpolated between slices", &interpolate);
    args.option("factor", 0, "K", "new slices per thick slice with --interpolate (0: about isotropic)", &factor,
                Range::at_least(0));
    args.option("output", 'o', "OUT", "surface file (.stl, .obj, .ply, .off, .vtk)", &output);
    args.option("json", 0, "FILE", "write a JSON summary", &json_path);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    limit_options(args, limits, {LimitKind::image, LimitKind::voxels});
    args.flag("strict", "fail when the mask has several components instead of keeping the largest", &strict);
    args.flag("force", "replace existing output files", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (output.empty()) throw UsageError("missing -o OUT");
    const geo::Smoother smoother = parse_smoother(smooth);
    const std::vector<int> chosen = label.empty() ? std::vector<int>{} : parse_organs(label, "")[0].labels;
    OutputSet outputs(overwrite_if(force), inputs);
    mesh_output(outputs, output, "-o");
    json_output(outputs, json_path, "--json");
    ThreadLimit limit(threads);

    const std::string& mask_path = inputs[0];
    note_activity("reading " + mask_path);
    const geo::LabelMap labels = geo::read_label_map(mask_path, nullptr, limits.nifti());
    std::vector<int> selected = chosen;
    if (selected.empty()) {
      const auto stats = geo::label_stats(labels);
      if (stats.empty()) throw FileError(mask_path, "no labels: the mask is empty");
      if (stats.size() != 1)
        throw UsageError(mask_path + " holds " + std::to_string(stats.size()) + " labels: choose one with --label");
      selected = {stats[0].label};
    }
    recon::InitialSurfaceOptions options;
    options.method = interpolate ? recon::SurfaceMethod::slice_interpolation : recon::SurfaceMethod::marching_cubes;
    options.interpolation_factor = factor;
    options.strict = strict;
    options.max_voxels = limits.voxels;
    note_activity("extracting the surface of " + mask_path);
    const recon::InitialSurface initial = recon::initial_surface(labels, selected, mask_path, options);
    const geo::Mesh mesh = geo::smooth(initial.mesh, smoother);
    const recon::SurfaceFacts facts = recon::surface_facts(mesh, initial.mask);
    write_mesh(outputs, output, mesh);
    Json j = recon::to_json(facts);
    j["input"] = mask_path;
    j["output"] = output;
    j["smooth"] = smooth;
    j["interpolate"] = interpolate;
    Json warnings = Json::array();
    for (const auto& w : initial.warnings) warnings.push_back(w);
    j["warnings"] = warnings;
    write_json(outputs, json_path, j);
    outputs.commit();
    // Reported once the outputs are in place: a failed run prints its error line only.
    for (const auto& w : initial.warnings) std::cerr << "pelvimesh surface: warning: " << w << "\n";
    std::cout << output << ": " << facts.report.summary() << "\n"
              << "  volume " << facts.volume_ml << " mL (mask " << facts.mask_volume_ml << " mL), native DSC "
              << facts.native_dsc << (facts.report.fe_ready() ? ", FE-ready" : ", NOT FE-ready") << "\n";
    return 0;
  });
}

}  // namespace pm::cli
