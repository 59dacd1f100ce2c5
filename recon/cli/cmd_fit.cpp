// pelvimesh fit: cold-start reconstruction of one or more organs from a label map by deforming an
// icosphere template (by default stretched along the organ's principal axes, coarse levels first)
// with the shared objective (recon/fit.h, docs/fit.md).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/file_io.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "recon/cli/args.h"
#include "recon/cli/label_args.h"
#include "recon/cli/limit_args.h"
#include "recon/cli/outputs.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/organ_summary.h"
#include "recon/tetra/tet_io.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"

namespace pm::cli {

namespace {

// "chamfer + 1 edge + 0.1 Laplacian ..." for the terms with a weight.
std::string objective_text(const optim::ObjectiveWeights& w) {
  std::string text = "chamfer";
  auto term = [&](double weight, const char* name) {
    if (weight != 0) text += " + " + number_text(weight) + " " + name;
  };
  term(w.edge, "edge");
  term(w.laplacian, "Laplacian");
  term(w.laplacian_norm, "|Laplacian|");
  term(w.normal, "normal");
  term(w.normal_consistency, "normal consistency");
  term(w.edge_length, "edge length^2");
  return text;
}

std::string convergence_csv(const std::vector<std::pair<std::string, recon::FitResult>>& fits) {
  std::string csv = recon::convergence_csv_header();
  for (const auto& [name, fit] : fits) csv += recon::convergence_csv_rows(name, fit.log);
  return csv;
}

}  // namespace

int run_fit(int argc, char** argv) {
  return run_guarded("fit", [&] {
    std::vector<std::string> inputs;
    recon::FitOptions options;
    // The defaults of the named options are the library's (recon/fit.h).
    std::string label, labels, output, out_dir, log_path, json_path, tetra_path, tetra_quality;
    std::string optimizer = options.optimizer == recon::Optimizer::adam ? "adam" : "sgd";
    std::string start_shape = options.start_shape == recon::FitStart::ellipsoid ? "ellipsoid" : "sphere";
    std::string target_surface = recon::default_fit_target == recon::SurfaceMethod::slice_interpolation ? "interpolated" : "mc";
    int threads = 0, log_every = 10, iterations = -1;
    double min_native_dsc = -1;
    Limits limits;
    bool strict = false, force = false, no_untangle = false, paper_objective = false;
    std::string data_source = options.data == recon::FitData::mask_staircase ? "mask" : "surface";
    optim::ObjectiveWeights& weights = options.objective.weights;
    const optim::ObjectiveWeights paper;  // the paper's weights (optim/objective.h)
    ArgParser args("fit",
                   "Cold-start reconstruction: deforms an icosphere template (stretched along the organ's principal\n"
                   "axes, coarse levels first, in the frame of the organ's initial surface) onto points sampled on\n"
                   "the cleaned mask's own voxel surface (or on the initial surface: --data) by minimising\n"
                   "    " + objective_text(weights) + "\n"
                   "then maps it back to world mm; folds are untangled and the surface polished (docs/fit.md,\n"
                   "docs/fidelity.md). --paper-objective: the paper's terms and weights (eq. 3-7).");
    args.positional("MASK", "label map (.nii / .nii.gz)", &inputs);
    args.option("label", 0, "N[,M...]", "one organ made of these labels", &label);
    args.option("labels", 0, "NAME=N,...", "several organs, e.g. bladder=1,uterus=2,rectum=3", &labels);
    args.option("iterations", 0, "N",
                "optimisation steps (default " + std::to_string(options.iterations) + ", and a fit that ends below "
                "--min-native-dsc runs again with " +
                    std::to_string(recon::retry_iterations(options)) +
                    "); given, exactly N unless --min-native-dsc is given too",
                &iterations, Range::at_least(0));
    args.option("min-native-dsc", 0, "D",
                "a fit that ends below native DSC D against its mask runs again from the start with " +
                    number_text(options.retry_factor) + "x the iterations (default " + number_text(options.min_native_dsc) +
                    "; 0: never)",
                &min_native_dsc, Range::at_least(0));
    args.option("template-level", 0, "L", "icosphere level of the template (4: 2562 vertices)", &options.template_level,
                Range::between(1, 6));
    args.option("optimizer", 0, "NAME", "adam or sgd (momentum " + number_text(options.momentum) + ")", &optimizer);
    args.option("lr", 0, "RATE", "learning rate", &options.learning_rate, Range::positive());
    args.option("seed", 0, "S", "seed of the point sampling", &options.seed);
    args.option("edge-weight", 0, "W", "weight of the edge-length term (alpha; the paper: " + number_text(paper.edge) + ")",
                &weights.edge, Range::at_least(0));
    args.option("laplacian-weight", 0, "W",
                "weight of the Laplacian term (beta; the paper: " + number_text(paper.laplacian) + ")", &weights.laplacian,
                Range::at_least(0));
    args.option("normal-weight", 0, "W", "weight of the normal term (gamma; the paper: " + number_text(paper.normal) + ")",
                &weights.normal, Range::at_least(0));
    args.option("consistency-weight", 0, "W", "weight of the normal consistency between neighbouring faces",
                &weights.normal_consistency, Range::at_least(0));
    args.option("laplacian-norm-weight", 0, "W", "weight of the unsquared uniform Laplacian (PyTorch3D's)",
                &weights.laplacian_norm, Range::at_least(0));
    args.flag("paper-objective", "the paper's objective: its terms and weights (the options above are ignored), fitted "
              "to the marching-cubes surface's points", &paper_objective);
    args.option("data", 0, "SOURCE", "what the target points are sampled on: mask (the cleaned mask's voxel surface) or "
                "surface (the initial surface, --target)", &data_source);
    args.option("target-points", 0, "N", "points sampled on the target", &options.target_points, Range::at_least(16));
    args.option("start", 0, "SHAPE", "sphere, or ellipsoid (the template stretched along the organ's principal axes)",
                &start_shape);
    args.option("coarse-levels", 0, "N", "fit N coarser icosphere levels first (coarse-to-fine)", &options.coarse_levels,
                Range::at_least(0));
    args.flag("no-untangle", "keep self-intersections the optimiser left (default: smooth them away locally)",
              &no_untangle);
    args.option("polish", 0, "N", "after untangling, N more steps from the untangled surface, kept if it stays clean (0: off)",
                &options.polish_iterations, Range::at_least(0));
    args.option("target", 0, "SURFACE",
                "initial surface fitted: interpolated (shape-based slice interpolation) or mc (marching cubes)",
                &target_surface);
    args.option("output", 'o', "OUT", "surface file for a single organ (.stl, .obj, .ply, .off, .vtk)", &output);
    args.option("out-dir", 0, "DIR", "directory for one NAME.stl per organ", &out_dir);
    args.option("log", 0, "FILE", "convergence log as CSV (terms and DSC vs the mask)", &log_path);
    args.option("log-every", 0, "K", "iterations between log rows", &log_every, Range::at_least(1));
    args.option("json", 0, "FILE", "JSON summary per organ", &json_path);
    args.option("tetra", 0, "MODEL", "also fill the fitted surfaces with tetrahedra: one model, one named volume per organ "
                "(.msh, .vtk, .inp; pelvimesh tetra's defaults)", &tetra_path);
    args.option("tetra-quality", 0, "FILE", "element quality of the --tetra model as JSON", &tetra_quality);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    limit_options(args, limits, {LimitKind::image, LimitKind::voxels, LimitKind::elements});
    args.flag("strict", "fail when a mask has several components", &strict);
    args.flag("force", "replace existing output files", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (iterations >= 0) {  // asked for: exactly that many, unless a DSC is asked for too
      options.iterations = iterations;
      options.min_native_dsc = 0;
    }
    if (min_native_dsc >= 0) options.min_native_dsc = min_native_dsc;
    const std::vector<Organ> organs = parse_organs(label, labels);
    if (optimizer == "adam") options.optimizer = recon::Optimizer::adam;
    else if (optimizer == "sgd") options.optimizer = recon::Optimizer::sgd_momentum;
    else throw UsageError("--optimizer: expected adam or sgd, got '" + optimizer + "'");
    if (start_shape == "sphere") options.start_shape = recon::FitStart::sphere;
    else if (start_shape == "ellipsoid") options.start_shape = recon::FitStart::ellipsoid;
    else throw UsageError("--start: expected sphere or ellipsoid, got '" + start_shape + "'");
    options.untangle = !no_untangle;
    if (data_source == "mask") options.data = recon::FitData::mask_staircase;
    else if (data_source == "surface") options.data = recon::FitData::initial_surface;
    else throw UsageError("--data: expected mask or surface, got '" + data_source + "'");
    if (paper_objective) {
      options.objective = recon::paper_objective();
      options.data = recon::FitData::initial_surface;
      target_surface = "mc";
    }
    recon::InitialSurfaceOptions surface_options;
    if (target_surface == "interpolated") surface_options.method = recon::SurfaceMethod::slice_interpolation;
    else if (target_surface == "mc") surface_options.method = recon::SurfaceMethod::marching_cubes;
    else throw UsageError("--target: expected interpolated or mc, got '" + target_surface + "'");
    surface_options.strict = strict;
    surface_options.max_voxels = limits.voxels;
    if (output.empty() == out_dir.empty()) throw UsageError("give exactly one of -o OUT or --out-dir DIR");
    if (!output.empty() && organs.size() != 1) throw UsageError("-o takes one organ; use --out-dir for several");
    if (!tetra_quality.empty() && tetra_path.empty()) throw UsageError("--tetra-quality needs --tetra MODEL");
    OutputSet files(overwrite_if(force), inputs);
    if (!out_dir.empty()) files.directory(out_dir, "--out-dir");
    std::vector<std::string> outputs;
    for (const auto& o : organs) {
      outputs.push_back(output.empty() ? (std::filesystem::path(out_dir) / (o.name + ".stl")).string() : output);
      mesh_output(files, outputs.back(), output.empty() ? "--out-dir" : "-o");
    }
    csv_output(files, log_path, "--log");
    json_output(files, json_path, "--json");
    tet_output(files, tetra_path, "--tetra");
    json_output(files, tetra_quality, "--tetra-quality");
    options.log_every = log_path.empty() ? 0 : log_every;
    ThreadLimit limit(threads);

    const std::string& mask_path = inputs[0];
    note_activity("reading " + mask_path);
    const geo::LabelMap label_map = geo::read_label_map(mask_path, nullptr, limits.nifti());
    std::vector<std::string> warnings_seen;  // printed once the outputs are in place
    const bool terminal = stderr_is_terminal();
    std::vector<std::pair<std::string, recon::FitResult>> fits;
    std::vector<geo::Mesh> meshes;
    Json summary = Json::object();
    summary["input"] = mask_path;
    Json organ_json = Json::array();
    for (std::size_t k = 0; k < organs.size(); ++k) {
      const Organ& organ = organs[k];
      note_activity("fitting " + organ.name + " of " + mask_path);
      const recon::InitialSurface initial = recon::initial_surface(label_map, organ.labels, mask_path, surface_options);
      for (const auto& w : initial.warnings) warnings_seen.push_back(organ.name + ": warning: " + w);
      recon::FitProgress progress;
      if (terminal)
        progress = [&, previous = -1, rerun = false](int it, double loss) mutable {
          rerun = rerun || it < previous;  // the retry below --min-native-dsc starts again at 0
          previous = it;
          const int total = rerun ? recon::retry_iterations(options) : options.iterations;
          if (it % 25 == 0)
            std::fprintf(stderr, "\rpelvimesh fit: %s %s%d/%d  loss %.5g   ", organ.name.c_str(), rerun ? "again " : "", it,
                         total, loss);
        };
      recon::FitResult fit = recon::fit_template(initial.mesh, options, &initial.mask, nullptr, progress);
      if (terminal) std::fprintf(stderr, "\r%*s\r", 70, "");
      const recon::SurfaceFacts facts = recon::surface_facts(fit.mesh, initial.mask);
      if (fit.untangle_events > 0) {
        std::ostringstream w;
        w << organ.name << ": warning: the optimiser folded the surface; untangled " << fit.self_intersections_fitted
          << " self-intersecting face pairs in " << fit.untangle_events << " round(s), moving vertices by at most "
          << fit.untangle_displacement / fit.frame.scale << " mm; " << fit.self_intersections << " pairs left";
        warnings_seen.push_back(w.str());
      }
      if (!facts.report.fe_ready())
        warnings_seen.push_back(organ.name + ": warning: the result is not FE-ready: " + facts.report.summary());
      std::string again;
      if (fit.retry.ran) {
        std::ostringstream a;
        a.precision(4);
        a << std::fixed << " (" << fit.retry.iterations << " of them a rerun: the first ended at native DSC "
          << fit.retry.first_native_dsc << (fit.retry.kept ? ")" : "; the first kept)");
        again = a.str();
      }
      std::printf("%-10s %5d vertices  %8.2f mL (mask %.2f)  native DSC %.4f  loss %.4g  %d iterations%s  %.2f s%s\n",
                  organ.name.c_str(), facts.vertices, facts.volume_ml, facts.mask_volume_ml, facts.native_dsc,
                  fit.final_terms.total, fit.iterations_run, again.c_str(), fit.seconds,
                  facts.report.fe_ready() ? "" : "  NOT FE-ready");
      Json j = recon::to_json(facts);
      j["organ"] = organ.name;
      j["labels"] = Json::array_of(organ.labels);
      j["output"] = outputs[k];
      j["iterations"] = fit.iterations_run;
      j["retried_below_dsc"] = recon::to_json(fit.retry);
      j["final_loss"] = fit.final_terms.total;
      j["final_chamfer"] = fit.final_terms.chamfer;
      j["seconds"] = fit.seconds;
      j["self_intersections_fitted"] = fit.self_intersections_fitted;
      j["untangle_events"] = fit.untangle_events;
      j["self_intersections"] = fit.self_intersections;
      Json warnings = Json::array();
      for (const auto& w : initial.warnings) warnings.push_back(w);
      j["warnings"] = warnings;
      organ_json.push_back(j);
      meshes.push_back(fit.mesh);
      fits.emplace_back(organ.name, std::move(fit));
    }
    // Everything computed: stage every output, then commit them together.
    for (std::size_t k = 0; k < organs.size(); ++k) write_mesh(files, outputs[k], meshes[k]);
    if (!log_path.empty()) files.write(log_path, convergence_csv(fits));
    summary["organs"] = organ_json;
    write_json(files, json_path, summary);
    std::string tetra_line;
    if (!tetra_path.empty()) {
      tetra::TetraOptions tetra_options;
      for (const auto& o : organs) tetra_options.names.push_back(o.name);
      tetra_options.max_elements = limits.elements;
      tetra::TetraLog tetra_log;
      note_activity("meshing the fitted surfaces with tetrahedra");
      const tetra::TetMesh model = tetra::tetrahedralize(meshes, tetra_options, &tetra_log);
      const tetra::QualityReport report = tetra::quality_report(model);
      files.write_with(tetra_path, [&](const std::string& tmp) { tetra::write_tet_mesh(tmp, model); });
      char line[256];
      std::snprintf(line, sizeof line,
                    "%s: %d nodes, %d tets, %zu volume(s) | SICN min %.3f, mean of 10 worst %.3f | SIGE min %.3f | "
                    "gamma min %.3f | %d inverted\n",
                    tetra_path.c_str(), report.num_nodes, report.num_tets, meshes.size(), report.sicn.min,
                    report.sicn.mean_worst10, report.sige.min, report.gamma.min, report.inverted);
      tetra_line = line;
      Json j = tetra::to_json(report);
      j["input"] = mask_path;
      j["output"] = tetra_path;
      j["improvement"] = tetra::to_json(tetra_log);
      write_json(files, tetra_quality, j);
    }
    files.commit();
    for (const auto& w : warnings_seen) std::cerr << "pelvimesh fit: " << w << "\n";
    std::fputs(tetra_line.c_str(), stdout);
    return 0;
  });
}

}  // namespace pm::cli
