// pelvimesh demo: the main job with no input files. It generates one phantom subject (bladder,
// uterus, rectum; fixed seed) in its output folder, reconstructs the patient with the bundled
// model as `pelvimesh reconstruct` does (surfaces, tets, JSON), and prints per organ how the hybrid
// result compares with the cold fit and the classic surfaces: native DSC against the mask, the
// distance to the phantom's true surface, iterations, time. --input MASK runs the same on a user's
// label map (no truth column then).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common/output_set.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "recon/cli/args.h"
#include "recon/cli/label_args.h"
#include "recon/demo.h"
#include "recon/model_location.h"
#include "recon/phantom/cohort.h"
#include "recon/phantom/phantom.h"
#include "recon/reconstruct_report.h"
#include "recon/tetra/tet_io.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"

namespace pm::cli {

namespace fs = std::filesystem;

namespace {

void print_organ(const recon::DemoOrgan& organ, bool truth) {
  std::printf("\n  %s (mask %.2f mL)\n  %-24s %8s %10s %10s%s %10s %9s %9s\n", organ.name.c_str(),
              organ.rows.front().facts.mask_volume_ml, "surface", "vertices", "volume mL", "native DSC",
              truth ? "  to truth mm" : "", "iterations", "FE-ready", "time ms");
  for (const auto& r : organ.rows) {
    char distance[32] = "";
    if (r.to_truth) std::snprintf(distance, sizeof distance, " %12.3f", r.to_truth->mean_symmetric);
    std::printf("  %-24s %8d %10.2f %10.4f%s %10d %9s %9.0f\n", recon::demo_method_name(r.method), r.facts.vertices,
                r.facts.volume_ml, r.facts.native_dsc, distance, r.iterations, r.facts.report.fe_ready() ? "yes" : "no",
                r.seconds * 1000.0);
  }
}

}  // namespace

int run_demo(int argc, char** argv) {
  return run_guarded("demo", [&] {
    std::string input, labels_text, out_dir = "pelvimesh-demo", json_path, model_path;
    std::uint64_t seed = 0;
    int threads = 0;
    bool force = false;
    recon::DemoOptions options;
    ArgParser args("demo",
                   "Runs the main job with no input files: generates one synthetic female pelvis (bladder, uterus,\n"
                   "rectum: the label map of a sagittal MRI and the true surfaces, as `pelvimesh phantom`) into\n"
                   "DIR/phantom, reconstructs it as `pelvimesh reconstruct` does with the bundled model (hybrid:\n"
                   "the network's hot start + " + std::to_string(options.hybrid.refine.iterations) +
                       " refinement steps, organs kept apart; surfaces, one tetrahedral model,\n"
                       "JSON), and compares each organ with marching cubes, Taubin smoothing, slice interpolation and\n"
                       "the " + std::to_string(options.fit.iterations) +
                       "-step cold fit: native DSC against the mask, mean symmetric distance to the true surface,\n"
                       "iterations, FE-ready, time. With --input, the same on a user's label map (no truth then).");
    args.option("input", 0, "MASK", "a label map to use instead of the generated phantom", &input);
    args.option("labels", 0, "NAME=N,...", "organs of --input (default: every label present, named labelN)",
                &labels_text);
    args.option("out-dir", 0, "DIR", "where the outputs go", &out_dir);
    args.option("model", 0, "FILE", "trained model (default: the bundled one)", &model_path);
    args.option("seed", 0, "S", "seed of the phantom subject and of the point sampling", &seed);
    args.option("json", 0, "FILE", "JSON summary (default: DIR/demo.json)", &json_path);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    args.flag("force", "replace outputs of an earlier run", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (input.empty() && !labels_text.empty()) throw UsageError("--labels needs --input MASK");
    if (threads < 0) throw UsageError("--threads must be >= 0");
    if (json_path.empty()) json_path = (fs::path(out_dir) / "demo.json").string();
    ThreadLimit limit(threads);

    // The organs, their label map and (for the phantom) their true surfaces.
    std::vector<recon::OrganRequest> organs;
    const bool phantom_subject = input.empty();
    const fs::path phantom_dir = fs::path(out_dir) / "phantom";
    if (!phantom_subject && !labels_text.empty())
      organs = parse_patient_organs(labels_text);
    OutputSet outputs(force ? Overwrite::allow : Overwrite::refuse, phantom_subject ? std::vector<std::string>{}
                                                                                   : std::vector<std::string>{input});
    outputs.directory(out_dir, "--out-dir");
    const std::string model_file = recon::find_model(model_path);
    outputs.input(model_file);
    recon::TrainedModel model = recon::load_trained_model(model_file);
    std::vector<geo::Mesh> truths;
    geo::LabelMap labels;
    if (phantom_subject) {
      // One subject of `pelvimesh phantom`, written with the demo's other outputs.
      phantom::PhantomOptions po;
      phantom::Subject subject = phantom::generate_subject(seed, 0, po);
      outputs.directory(phantom_dir.string(), "--out-dir");
      input = (phantom_dir / "labels.nii.gz").string();
      outputs.file(input, "--out-dir", {".nii.gz"});
      outputs.write_with(input, [&](const std::string& tmp) { geo::write_label_map(tmp, subject.labels); });
      for (const phantom::Organ o : phantom::kOrgans) {
        organs.push_back({phantom::organ_name(o), po.labels[int(o)]});
        truths.push_back(subject.surfaces[int(o)]);
        const std::string stl = (phantom_dir / (organs.back().name + ".stl")).string();
        outputs.file(stl, "--out-dir", {".stl"});
        outputs.write_with(stl, [&](const std::string& tmp) { geo::write_mesh(tmp, truths.back()); });
      }
      labels = std::move(subject.labels);
    } else {
      labels = geo::read_label_map(input);
    }
    if (organs.empty())
      for (const auto& s : geo::label_stats(labels)) organs.push_back({"label" + std::to_string(s.label), s.label});
    if (organs.empty()) throw FileError(input, "no labels: the label map is empty");
    auto output_of = [&](const std::string& organ, recon::DemoMethod m) {
      return (fs::path(out_dir) / (m == recon::DemoMethod::hybrid ? organ + ".stl"
                                                                   : organ + "_" + recon::demo_method_name(m) + ".stl"))
          .string();
    };
    for (const auto& o : organs) {
      for (const recon::DemoMethod m : recon::kDemoMethods) outputs.file(output_of(o.name, m), "--out-dir", {".stl"});
      outputs.file(output_of(o.name, recon::DemoMethod::hybrid), "--out-dir", {".stl"});
    }
    const std::string tetra_path = (fs::path(out_dir) / "model.msh").string();
    outputs.file(tetra_path, "--out-dir", {".msh"});
    outputs.file(json_path, "--json", {".json"});
    std::cout << "pelvimesh demo: " << input
              << (phantom_subject ? " (generated phantom, seed " + std::to_string(seed) + ")" : "") << "\n  " << labels.dims[0]
              << " x " << labels.dims[1] << " x " << labels.dims[2] << " voxels; model " << model.name << " "
              << model.version << " (" << model.checksum << ")\n";

    options.fit.seed = seed;
    options.hybrid.seed = seed;
    const recon::DemoPatient demo = recon::demo_patient(labels, organs, model, truths, input, options);
    tetra::TetraOptions tetra_options;
    std::vector<geo::Mesh> surfaces;
    for (const auto& o : demo.hybrid.organs) {
      tetra_options.names.push_back(o.name);
      surfaces.push_back(o.fit.mesh);
    }
    const tetra::TetMesh tets = tetra::tetrahedralize(surfaces, tetra_options);
    const tetra::QualityReport quality = tetra::quality_report(tets);

    for (const auto& w : recon::reconstruction_warnings(demo.hybrid)) std::cerr << "pelvimesh demo: warning: " << w << "\n";
    Json organ_json = Json::array();
    for (const recon::DemoOrgan& organ : demo.organs) {
      print_organ(organ, phantom_subject);
      Json rows = Json::array();
      for (const auto& r : organ.rows) {
        const std::string file = output_of(organ.name, r.method);
        outputs.write_with(file, [&](const std::string& tmp) { geo::write_mesh(tmp, r.mesh); });
        Json j = recon::to_json(r);
        j["file"] = file;
        rows.push_back(j);
      }
      Json o = Json::object();
      o["organ"] = organ.name;
      o["label"] = organ.label;
      if (phantom_subject) o["truth"] = (phantom_dir / (organ.name + ".stl")).string();
      o["surfaces"] = rows;
      organ_json.push_back(o);
    }
    outputs.write_with(tetra_path, [&](const std::string& tmp) { tetra::write_tet_mesh(tmp, tets); });
    std::printf("\n  %s: %d tets, one volume per organ | SICN min %.3f, mean of 10 worst %.3f | %d inverted\n",
                tetra_path.c_str(), quality.num_tets, quality.sicn.min, quality.sicn.mean_worst10, quality.inverted);
    Json summary = Json::object();
    summary["input"] = input;
    if (phantom_subject) {
      summary["phantom"] = phantom_dir.string();
      summary["seed"] = static_cast<unsigned long long>(seed);
    }
    summary["organs"] = organ_json;
    std::vector<std::string> hybrid_files;
    for (const auto& o : organs) hybrid_files.push_back(output_of(o.name, recon::DemoMethod::hybrid));
    summary["reconstruction"] = recon::reconstruction_json(demo.hybrid, model, input, hybrid_files, {});
    Json t = tetra::to_json(quality);
    t["output"] = tetra_path;
    summary["tetra"] = t;
    outputs.write(json_path, summary.dump(2) + "\n");
    outputs.commit();
    if (phantom_subject)
      std::cout << "\n  to truth: mean symmetric point-to-surface distance to the phantom's true surface ("
                << options.distance_samples << " samples per surface)\n";
    std::cout << "\n  wrote the hybrid surfaces ORGAN.stl, the comparison surfaces ORGAN_METHOD.stl, " << tetra_path
              << " and " << json_path << " in " << out_dir << "\n";
    return 0;
  });
}

}  // namespace pm::cli
