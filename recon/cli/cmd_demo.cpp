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
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    args.flag("force", "replace outputs of an earlier run", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (input.empty() && !labels_text.empty()) throw UsageError("--labels needs --input MASK");
    if (json_path.empty()) json_path = (fs::path(out_dir) / "demo.json").string();
    ThreadLimit limit(threads);

    // The organs, their label map and (for the phantom) their true surfaces. The phantom is one of
    // the outputs: staged with the others, and read from memory as the files will hold it.
    std::vector<Organ> organs;
    std::vector<std::string> truth_files;
    std::vector<geo::Mesh> truths;
    const std::string phantom_dir = (fs::path(out_dir) / "phantom").string();
    phantom::CohortOptions cohort;
    cohort.subjects = 1;
    cohort.seed = seed;
    const bool generated = input.empty();
    if (generated) {
      input = (fs::path(phantom_dir) / phantom::subject_id(0, 1) / "labels.nii.gz").string();
      for (const phantom::Organ o : phantom::kOrgans) {
        organs.push_back({phantom::organ_name(o), {cohort.phantom.labels[int(o)]}});
        truth_files.push_back((fs::path(phantom_dir) / phantom::subject_id(0, 1) / (organs.back().name + ".stl")).string());
      }
    } else if (!labels_text.empty()) {
      organs = parse_organs("", labels_text);
    }
    OutputSet outputs(overwrite_if(force), generated ? std::vector<std::string>{} : std::vector<std::string>{input});
    outputs.directory(out_dir, "--out-dir");
    auto output_of = [&](const std::string& organ, recon::DemoMethod m) {
      return (fs::path(out_dir) / (organ + "_" + recon::demo_method_name(m) + ".stl")).string();
    };
    for (const auto& o : organs)
      for (const recon::DemoMethod m : recon::kDemoMethods) mesh_output(outputs, output_of(o.name, m), "--out-dir");
    json_output(outputs, json_path, "--json");

    Json summary = Json::object();
    geo::LabelMap labels;
    if (!generated) {
      summary["input"] = input;
      note_activity("reading " + input);
      labels = geo::read_label_map(input);
    } else {
      std::vector<phantom::Subject> subjects;
      note_activity("generating the phantom");
      phantom::write_cohort(outputs, phantom_dir, cohort, &subjects);
      labels = std::move(subjects[0].labels);
      // The true surfaces as the STL files store them (floats, equal vertices welded).
      for (const phantom::Organ o : phantom::kOrgans)
        truths.push_back(geo::read_stl(geo::write_stl(subjects[0].surfaces[int(o)], geo::MeshEncoding::binary),
                                       truth_files[int(o)]));
      summary["phantom"] = phantom_dir;
      summary["seed"] = static_cast<unsigned long long>(seed);
      summary["input"] = input;
    }
    const auto stats = geo::label_stats(labels);
    if (stats.empty()) throw FileError(input, "no labels: the mask is empty");
    if (organs.empty())
      for (const auto& s : stats) {
        organs.push_back({"label" + std::to_string(s.label), {s.label}});
        for (const recon::DemoMethod m : recon::kDemoMethods)
          mesh_output(outputs, output_of(organs.back().name, m), "--out-dir");
      }
    std::cout << "pelvimesh demo: " << input << (truth_files.empty() ? "" : " (generated phantom, seed " + std::to_string(seed) + ")")
              << "\n  " << labels.dims[0] << " x " << labels.dims[1] << " x " << labels.dims[2] << " voxels, "
              << geo::orientation_code(labels.voxel_to_world) << "\n";

    recon::DemoOptions options;
    options.fit.seed = seed;
    Json organ_json = Json::array();
    std::vector<std::pair<std::string, geo::Mesh>> meshes;
    std::vector<std::string> warnings;  // printed once the outputs are in place
    for (std::size_t k = 0; k < organs.size(); ++k) {
      const Organ& organ = organs[k];
      note_activity("reconstructing " + organ.name);
      const std::vector<recon::DemoResult> rows =
          recon::demo_organ(labels, organ.labels, input, truths.empty() ? nullptr : &truths[k], options);
      for (const auto& w : rows.front().warnings) warnings.push_back(organ.name + ": warning: " + w);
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
    // Everything computed: stage the surfaces and the summary, then commit all outputs together.
    for (const auto& [file, mesh] : meshes) write_mesh(outputs, file, mesh);
    summary["organs"] = organ_json;
    write_json(outputs, json_path, summary);
    outputs.commit();
    for (const auto& w : warnings) std::cerr << "pelvimesh demo: " << w << "\n";
    if (!truth_files.empty())
      std::cout << "\n  to truth: mean symmetric point-to-surface distance to the phantom's true surface ("
                << options.distance_samples << " samples per surface)\n";
    std::cout << "\n  wrote " << meshes.size() << " surfaces ORGAN_METHOD.stl to " << out_dir
              << " and " << json_path << "\n";
    return 0;
  });
}

}  // namespace pm::cli
