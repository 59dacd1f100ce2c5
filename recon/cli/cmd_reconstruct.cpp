// pelvimesh reconstruct: the main job. A patient's organs from a label map by the hybrid method:
// the trained network's hot start, refinement by the shared objective, organs kept apart, checked;
// optionally one tetrahedral model with a named volume per organ.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "common/output_set.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "recon/cli/args.h"
#include "recon/cli/label_args.h"
#include "recon/cli/limit_args.h"
#include "recon/cli/outputs.h"
#include "recon/model_location.h"
#include "recon/organ_summary.h"
#include "recon/reconstruct.h"
#include "recon/reconstruct_report.h"
#include "recon/tetra/tet_io.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"

namespace pm::cli {

namespace {

void print_reconstruction(const recon::Reconstruction& r, const recon::TrainedModel& model,
                          const std::vector<std::string>& outputs) {
  std::printf("model %s %s (%s)\n", model.name.c_str(), model.version.c_str(), model.checksum.c_str());
  for (std::size_t k = 0; k < r.organs.size(); ++k) {
    const recon::OrganReconstruction& o = r.organs[k];
    const recon::SurfaceFacts f = recon::surface_facts(o.fit.mesh, o.input.initial.mask);
    const auto dsc_text = [](double dsc) {
      char text[32];
      std::snprintf(text, sizeof text, "%.4f", dsc);
      return std::string(text);
    };
    std::string fallback;
    if (o.cold_fallback.ran)
      fallback = o.cold_fallback.kept ? "; the extended run ended at native DSC " + dsc_text(o.cold_fallback.extended_native_dsc) + ", the cold fit replaced it"
                                      : "; the cold fit ended at native DSC " + dsc_text(o.cold_fallback.cold_native_dsc) + ", not kept";
    std::printf("%-10s %5d vertices  %8.2f mL (mask %.2f)  native DSC %.4f  start %.2f mm (HD95 %.2f)  %d iterations (%s%s%s%s%s)  %.2f s  %s%s\n",
                o.name.c_str(), f.vertices, f.volume_ml, f.mask_volume_ml, f.native_dsc, o.start_distance_mm, o.start_hd95_mm,
                o.fit.iterations_run, recon::schedule_name(o.schedule), o.extended_by == recon::ExtendedBy::none ? "" : ": ",
                recon::extended_by_name(o.extended_by), o.fit.retry.ran ? "; run again below the native DSC" : "",
                fallback.c_str(), o.seconds(), outputs[k].c_str(),
                o.report.fe_ready() ? "" : "  NOT FE-ready");
  }
}

}  // namespace

int run_reconstruct(int argc, char** argv) {
  return run_guarded("reconstruct", [&] {
    std::vector<std::string> inputs;
    std::string labels, out_dir, model_path, format = "stl", tetra_path, json_path, log_path;
    recon::ReconstructOptions options;
    Limits limits;
    int threads = 0, log_every = 10, iterations = -1;
    bool force = false, no_separate = false, no_extend_folded = false, no_cold_fallback = false;
    ArgParser args("reconstruct",
                   "The main job (the paper's hybrid inference): for each organ of a label map, the trained network\n"
                   "predicts the sphere template's deformation from the organ's initial surface (hot start), then the\n"
                   "fit's objective refines it for a few iterations; organs of the patient are kept from growing into\n"
                   "each other, every surface is checked FE-ready, and one NAME.<format> per organ is written in\n"
                   "world mm. The model is --model, else $PELVIMESH_MODEL, else the bundled one.");
    args.positional("LABELMAP", "label map (.nii / .nii.gz)", &inputs);
    args.option("labels", 0, "NAME=N,...", "the organs, e.g. bladder=1,uterus=2,rectum=3 (a name the model does not know "
                "uses its organ-agnostic mode)", &labels);
    args.option("out-dir", 0, "DIR", "where the surfaces go (created if needed)", &out_dir);
    args.option("model", 0, "FILE", "trained model (default: the bundled one)", &model_path);
    args.option("iterations", 0, "N",
                "refinement steps from the hot start, exactly (0: the network's output alone) (default " +
                    std::to_string(options.refine.iterations) + ", or " + std::to_string(options.extended_iterations) +
                    " for an organ whose start is far from the data: see --far-start)",
                &iterations, Range::at_least(0));
    args.option("far-start", 0, "K",
                "without --iterations: an organ whose start is farther than K voxels (mean distance to the mask's "
                "surface; a voxel = cbrt of its volume) from the data gets the cold fit's iterations (0: never)",
                &options.far_start_voxels, Range::at_least(0));
    args.option("far-start-hd95", 0, "K",
                "without --iterations: ... or whose HD95 to the data is farther than K voxels (a part the start "
                "misses) (0: never)",
                &options.far_start_hd95_voxels, Range::at_least(0));
    args.option("min-native-dsc", 0, "D",
                "without --iterations: an organ whose short refinement ends below native DSC D against its mask "
                "is refined again with the cold fit's iterations; one whose extended run still ends below D is "
                "fitted cold from the fit's own start, kept if its native DSC is higher (0: never)",
                &options.min_native_dsc, Range::at_least(0));
    args.option("format", 0, "EXT", "surface format: stl, obj, ply or vtk", &format);
    args.option("tetra", 0, "MODEL", "also one tetrahedral model, one named volume per organ (.msh, .vtk, .inp)", &tetra_path);
    args.option("json", 0, "FILE", "JSON summary: per organ volume, area, native DSC, times; contacts; model", &json_path);
    args.option("log", 0, "FILE", "convergence log of the refinement as CSV (as pelvimesh fit writes it)", &log_path);
    args.option("log-every", 0, "K", "iterations between log rows", &log_every, Range::at_least(1));
    args.option("seed", 0, "S", "seed of the input points and the refinement's samples", &options.seed);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    limit_options(args, limits, {LimitKind::image, LimitKind::voxels, LimitKind::elements});
    args.flag("no-extend-folded",
              "without --iterations: do not refine again with the cold fit's iterations an organ whose short "
              "refinement folded (crossing faces untangled at its end)",
              &no_extend_folded);
    args.flag("no-cold-fallback",
              "keep the extended run of an organ even when it ends below --min-native-dsc (no cold fit after it)",
              &no_cold_fallback);
    args.flag("no-separate", "do not keep the organs apart (no exclusion term, no contact repair)", &no_separate);
    args.flag("force", "replace existing output files", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (labels.empty()) throw UsageError("--labels NAME=N,... is required");
    if (out_dir.empty()) throw UsageError("--out-dir DIR is required");
    if (format != "stl" && format != "obj" && format != "ply" && format != "vtk")
      throw UsageError("--format: expected stl, obj, ply or vtk, got '" + format + "'");
    std::vector<recon::OrganRequest> organs = parse_patient_organs(labels);
    if (iterations >= 0) {  // asked for: exactly that many, for every organ
      options.refine.iterations = iterations;
      options.far_start_voxels = 0;
      options.far_start_hd95_voxels = 0;
      options.min_native_dsc = 0;
      options.extend_folded = false;
    }
    if (no_extend_folded) options.extend_folded = false;
    if (no_cold_fallback) options.cold_fallback = false;
    options.separate_organs = !no_separate;
    options.max_voxels = limits.voxels;
    options.refine.log_every = log_path.empty() ? 0 : log_every;

    const std::string& input = inputs[0];
    OutputSet outputs(force ? Overwrite::allow : Overwrite::refuse, {input});
    outputs.directory(out_dir, "--out-dir");
    std::vector<std::string> surface_paths;
    for (const auto& o : organs) {
      surface_paths.push_back((std::filesystem::path(out_dir) / (o.name + "." + format)).string());
      outputs.file(surface_paths.back(), "--out-dir", {"." + format});
    }
    if (!tetra_path.empty()) outputs.file(tetra_path, "--tetra", {".msh", ".vtk", ".inp"});
    if (!json_path.empty()) outputs.file(json_path, "--json", {".json"});
    if (!log_path.empty()) outputs.file(log_path, "--log", {".csv"});
    ThreadLimit limit(threads);

    const auto t0 = std::chrono::steady_clock::now();
    const std::string model_file = recon::find_model(model_path);
    outputs.input(model_file);
    recon::TrainedModel model = recon::load_trained_model(model_file);
    const geo::LabelMap label_map = geo::read_label_map(input, nullptr, limits.nifti());
    const double seconds_read = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    recon::Reconstruction result = recon::reconstruct(label_map, organs, model, options, input);
    recon::ReconstructTimes times{seconds_read};
    tetra::TetMesh tets;
    tetra::QualityReport quality;
    if (!tetra_path.empty()) {
      const auto t1 = std::chrono::steady_clock::now();
      tetra::TetraOptions tetra_options;
      tetra_options.max_elements = limits.elements;
      std::vector<geo::Mesh> meshes;
      for (const auto& o : result.organs) {
        tetra_options.names.push_back(o.name);
        meshes.push_back(o.fit.mesh);
      }
      tets = tetra::tetrahedralize(meshes, tetra_options);
      quality = tetra::quality_report(tets);
      times.tets = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    }

    print_reconstruction(result, model, surface_paths);
    for (const auto& w : recon::reconstruction_warnings(result)) std::cerr << "pelvimesh reconstruct: warning: " << w << "\n";
    for (std::size_t k = 0; k < result.organs.size(); ++k)
      outputs.write_with(surface_paths[k], [&](const std::string& tmp) { geo::write_mesh(tmp, result.organs[k].fit.mesh); });
    if (!tetra_path.empty()) {
      outputs.write_with(tetra_path, [&](const std::string& tmp) { tetra::write_tet_mesh(tmp, tets); });
      std::printf("%s: %d nodes, %d tets, %zu volume(s) | SICN min %.3f, mean of 10 worst %.3f | %d inverted\n",
                  tetra_path.c_str(), quality.num_nodes, quality.num_tets, result.organs.size(), quality.sicn.min,
                  quality.sicn.mean_worst10, quality.inverted);
    }
    if (!log_path.empty()) outputs.write(log_path, recon::convergence_csv(result));
    if (!json_path.empty()) {
      Json summary = recon::reconstruction_json(result, model, input, surface_paths, times);
      if (!tetra_path.empty()) {
        Json t = tetra::to_json(quality);
        t["output"] = tetra_path;
        summary["tetra"] = t;
      }
      outputs.write(json_path, summary.dump(2) + "\n");
    }
    outputs.commit();
    return 0;  // a result that is not FE-ready is reported (stderr, JSON), as fit does
  });
}

}  // namespace pm::cli
