// pelvimesh demo: the main job with no input files. It generates one phantom subject (bladder,
// uterus, rectum; fixed seed) in its output folder, reconstructs each organ by every method of
// recon/demo.h, and prints how each agrees with the mask and how far it lies from the phantom's
// true surface. --input MASK runs the same on a user's label map (no truth column then).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "recon/cli/args.h"
#include "recon/cli/label_args.h"
#include "recon/cli/outputs.h"
#include "recon/demo.h"
#include "recon/phantom/cohort.h"

namespace pm::cli {

namespace fs = std::filesystem;

int run_demo(int argc, char** argv) {
  return run_guarded("demo", [&] {
    std::string input, labels_text, out_dir = "pelvimesh-demo", json_path;
    std::uint64_t seed = 0;
    int threads = 0;
    bool force = false;
    ArgParser args("demo",
                   "Runs the main job with no input files: generates one synthetic female pelvis (bladder, uterus,\n"
                   "rectum: the label map of a sagittal MRI and the true surfaces, as `pelvimesh phantom`) into\n"
                   "DIR/phantom, and reconstructs each organ by marching cubes, marching cubes + Taubin smoothing,\n"
                   "shape-based slice interpolation and the cold-start template fit (as `pelvimesh fit`). Prints per\n"
                   "organ and surface the counts, volume, native DSC against the mask, the mean symmetric distance\n"
                   "to the true surface, whether it is FE-ready and the time; writes each surface as STL and a\n"
                   "JSON summary. With --input, the same on a user's label map (no true surface then).");
    args.option("input", 0, "MASK", "a label map to use instead of the generated phantom", &input);
    args.option("labels", 0, "NAME=N,...", "organs of --input (default: every label present, named labelN)",
                &labels_text);
    args.option("out-dir", 0, "DIR", "where the outputs go", &out_dir);
    args.option("seed", 0, "S", "seed of the phantom subject and of the fit's point sampling", &seed);
    args.option("json", 0, "FILE", "JSON summary (default: DIR/demo.json)", &json_path);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads);
    args.flag("force", "replace outputs of an earlier run", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (input.empty() && !labels_text.empty()) throw UsageError("--labels needs --input MASK");
    if (json_path.empty()) json_path = (fs::path(out_dir) / "demo.json").string();
    ThreadLimit limit(threads);

    // The organs, their label map and (for the phantom) their true surfaces.
    std::vector<Organ> organs;
    std::vector<std::string> truth_files;
    const std::string phantom_dir = (fs::path(out_dir) / "phantom").string();
    phantom::CohortOptions cohort;
    cohort.subjects = 1;
    cohort.seed = seed;
    cohort.overwrite = force ? Overwrite::allow : Overwrite::refuse;
    if (input.empty()) {
      input = (fs::path(phantom_dir) / phantom::subject_id(0, 1) / "labels.nii.gz").string();
      for (const phantom::Organ o : phantom::kOrgans) {
        organs.push_back({phantom::organ_name(o), {cohort.phantom.labels[int(o)]}});
        truth_files.push_back((fs::path(phantom_dir) / phantom::subject_id(0, 1) / (organs.back().name + ".stl")).string());
      }
    } else if (!labels_text.empty()) {
      organs = parse_organs("", labels_text);
    }
    std::vector<std::string> inputs{input};
    ensure_directory(out_dir);
    auto output_of = [&](const std::string& organ, recon::DemoMethod m) {
      return (fs::path(out_dir) / (organ + "_" + recon::demo_method_name(m) + ".stl")).string();
    };
    for (const auto& o : organs)
      for (const recon::DemoMethod m : recon::kDemoMethods) check_output(output_of(o.name, m), inputs, force);
    check_output(json_path, inputs, force);

    Json summary = Json::object();
    if (truth_files.empty()) {
      summary["input"] = input;
    } else {
      phantom::write_cohort(phantom_dir, cohort);
      summary["phantom"] = phantom_dir;
      summary["seed"] = static_cast<unsigned long long>(seed);
      summary["input"] = input;
    }
    geo::NiftiInfo info;
    const geo::LabelMap labels = geo::read_label_map(input, &info);
    const auto stats = geo::label_stats(labels);
    if (stats.empty()) throw FileError(input, "the mask is empty");
    if (organs.empty())
      for (const auto& s : stats) {
        organs.push_back({"label" + std::to_string(s.label), {s.label}});
        for (const recon::DemoMethod m : recon::kDemoMethods) check_output(output_of(organs.back().name, m), inputs, force);
      }
    std::cout << "pelvimesh demo: " << input << (truth_files.empty() ? "" : " (generated phantom, seed " + std::to_string(seed) + ")")
              << "\n  " << info.dim[0] << " x " << info.dim[1] << " x " << info.dim[2] << " voxels, " << info.orientation
              << "\n";

    recon::DemoOptions options;
    options.fit.seed = seed;
    Json organ_json = Json::array();
    std::vector<std::pair<std::string, geo::Mesh>> meshes;
    for (std::size_t k = 0; k < organs.size(); ++k) {
      const Organ& organ = organs[k];
      geo::Mesh truth;
      if (!truth_files.empty()) truth = geo::read_mesh(truth_files[k]);
      const std::vector<recon::DemoResult> rows =
          recon::demo_organ(labels, organ.labels, input, truth_files.empty() ? nullptr : &truth, options);
      for (const auto& w : rows.front().warnings) std::cerr << "pelvimesh demo: " << organ.name << ": warning: " << w << "\n";
      std::printf("\n  %s (mask %.2f mL)\n  %-24s %8s %8s %10s %10s%s %9s %9s\n", organ.name.c_str(),
                  rows.front().facts.mask_volume_ml, "surface", "vertices", "faces", "volume mL", "native DSC",
                  truth_files.empty() ? "" : "  to truth mm", "FE-ready", "time ms");
      Json surfaces = Json::array();
      for (const auto& r : rows) {
        char distance[32] = "";
        if (r.to_truth) std::snprintf(distance, sizeof distance, " %12.3f", r.to_truth->mean_symmetric);
        std::printf("  %-24s %8d %8d %10.2f %10.4f%s %9s %9.0f\n", recon::demo_method_name(r.method), r.facts.vertices,
                    r.facts.faces, r.facts.volume_ml, r.facts.native_dsc, distance,
                    r.facts.report.fe_ready() ? "yes" : "no", r.seconds * 1000.0);
        const std::string file = output_of(organ.name, r.method);
        Json j = recon::to_json(r);
        j["file"] = file;
        surfaces.push_back(j);
        meshes.emplace_back(file, r.mesh);
      }
      Json o = Json::object();
      o["organ"] = organ.name;
      o["labels"] = Json::array_of(organ.labels);
      if (!truth_files.empty()) o["truth"] = truth_files[k];
      o["surfaces"] = surfaces;
      organ_json.push_back(o);
    }
    // Everything computed: now write, each file atomically.
    for (const auto& [file, mesh] : meshes) geo::write_mesh(file, mesh);
    summary["organs"] = organ_json;
    write_json(json_path, summary);
    if (!truth_files.empty())
      std::cout << "\n  to truth: mean symmetric point-to-surface distance to the phantom's true surface ("
                << options.distance_samples << " samples per surface)\n";
    std::cout << "\n  wrote " << meshes.size() << " surfaces ORGAN_METHOD.stl to " << out_dir
              << " and " << json_path << "\n";
    return 0;
  });
}

}  // namespace pm::cli
