// pelvimesh evaluate: the paper's Tables 1-3 and Figures 5-6 on a phantom cohort's test split or a
// manifest, with statistics, resumable. The work is recon/evaluate/'s; this file parses the
// options, calls the phases and prints.
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "common/output_set.h"
#include "common/parallel.h"
#include "recon/cli/args.h"
#include "recon/cli/outputs.h"
#include "recon/evaluate/case_list.h"
#include "recon/evaluate/report.h"
#include "recon/evaluate/runner.h"
#include "recon/model_location.h"

namespace pm::cli {

namespace {

namespace fs = std::filesystem;

std::string duration_text(double seconds) {
  char b[32];
  if (seconds < 60) std::snprintf(b, sizeof b, "%.0fs", seconds);
  else if (seconds < 3600) std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(seconds) / 60, static_cast<int>(seconds) % 60);
  else std::snprintf(b, sizeof b, "%dh%02dm", static_cast<int>(seconds) / 3600, static_cast<int>(seconds) % 3600 / 60);
  return b;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

// "1dconv=a.pmw,full=b.pmw" -> {(1dconv, a.pmw), (full, b.pmw)}.
std::vector<std::pair<std::string, std::string>> parse_ablations(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  if (text.empty()) return out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
      throw UsageError("--ablation: expected NAME=MODEL[,NAME=MODEL...], got '" + item + "'");
    const std::string name = item.substr(0, eq);
    for (char c : name)
      if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '_'))
        throw UsageError("--ablation: the name '" + name + "' may hold only a-z, 0-9, '-' and '_'");
    for (const eval::MethodSpec& m : eval::available_methods(true, {}))
      if (m.name == name) throw UsageError("--ablation: '" + name + "' is the name of a built-in method");
    for (const auto& [n, p] : out)
      if (n == name) throw UsageError("--ablation: '" + name + "' given twice");
    out.emplace_back(name, item.substr(eq + 1));
  }
  return out;
}

std::optional<recon::train::Split> parse_split(const std::string& s) {
  if (s.empty()) return std::nullopt;
  if (s == "test") return recon::train::Split::test;
  if (s == "val") return recon::train::Split::val;
  if (s == "train") return recon::train::Split::train;
  throw UsageError("--split: expected test, val or train, got '" + s + "'");
}

eval::TetSettings parse_tet_settings(const std::string& s) {
  if (s == "paper") return eval::TetSettings::paper;
  if (s == "pipeline") return eval::TetSettings::pipeline;
  throw UsageError("--tet-settings: expected paper or pipeline, got '" + s + "'");
}

}  // namespace

int run_evaluate(int argc, char** argv) {
  return run_guarded("evaluate", [&] {
    bool quick = false;
    for (int a = 2; a < argc; ++a) quick = quick || std::string(argv[a]) == "--quick";
    std::vector<std::string> inputs;
    std::string out_dir, json_path, model_path, ablation_text, methods_text, split_text, tet_settings_text = "paper";
    int placements = 1, threads = 0, tet_scans = 3;
    std::uint64_t seed = 0;
    bool force = false;
    eval::MethodOptions method;
    if (quick) {  // the test-suite preset: every phase, a fraction of the work
      method.fit.iterations = 60;
      method.fit.template_level = 3;
      method.fit.coarse_levels = 1;
      method.fit.target_points = 1500;
      method.fit.min_native_dsc = 0;  // fixed budgets
      method.curve_every = 10;
      method.measure.cd_samples = method.measure.distance_samples = 1500;
      method.measure.curve_samples = 500;
      method.hybrid_iterations = 20;
      tet_scans = 1;  // and the template methods only (tets_methods below)
    }
    ArgParser args("evaluate",
                   "Reproduces the paper's tables and figures on cases whose true surfaces are known: every organ of\n"
                   "a phantom cohort's test split (or of a manifest CSV mask,label,organ[,truth_surface][,split]) reconstructed\n"
                   "by each method (marching cubes, + Laplacian / Taubin / HC / windowed sinc, slice interpolation, the\n"
                   "cold fit, the network alone, the hybrid, the hot-start refinement, ablation models) and measured (CD, DSC, NC, LS, ELC,\n"
                   "normalised scores; distance and HD95 to the truth; native DSC; self-intersections; tet quality).\n"
                   "Writes DIR/tables.md (means, 95% CI, paired t-tests; the paper's numbers beside ours),\n"
                   "DIR/cases.csv, DIR/summary.json and SVG figures. Resumable: each row is cached in DIR/cache and\n"
                   "a rerun computes only what is missing or stale (another binary, input or option).");
    args.positional("INPUT", "phantom cohort folder (pelvimesh phantom) or manifest .csv", &inputs);
    args.option("out-dir", 0, "DIR", "where the tables, figures and the cache go", &out_dir);
    args.option("model", 0, "MODEL", "trained model for the network rows (default: the bundled model, as reconstruct "
                "finds it; without one the network rows are left out)", &model_path);
    args.option("ablation", 0, "NAME=MODEL,...", "ablation models, each a network-alone row: 1dconv and full (stage 1 only; "
                "Table 2), full and semi (stage 2 only; Fig. 5)", &ablation_text);
    args.option("methods", 0, "LIST", "comma-separated subset: mc,laplacian,taubin,hc,wsinc,interp,cold,network,hybrid,hot,NAME "
                "(default: all available)", &methods_text);
    args.option("placements", 0, "K", "slice placements per scan: the label map, then K-1 re-rasterisations of the true "
                "surfaces at random slice phases", &placements);
    args.option("split", 0, "NAME", "the split evaluated: test, val or train (without it: a cohort's test split, every row of a manifest)", &split_text);
    args.option("iterations", 0, "N", "cold-fit iterations (and of the hot-start refinement `hot`)", &method.fit.iterations);
    args.option("hybrid-iterations", 0, "N", "refinement iterations of the hybrid (the paper's 100; as in reconstruct, an organ whose start is farther "
                "than one voxel from the data gets the cold fit's --iterations, through its coarse levels)", &method.hybrid_iterations);
    args.option("curve-every", 0, "K", "a Fig. 6 curve point every K iterations (0: no curves)", &method.curve_every);
    args.option("tet-scans", 0, "N", "tetrahedralise (Table 3) the first N scans' organs (-1: all, 0: none)", &tet_scans);
    args.option("tet-settings", 0, "NAME", "paper (Gmsh Delaunay on the surface as given) or pipeline (pelvimesh tetra's "
                "remeshing and improvement)", &tet_settings_text);
    args.option("seed", 0, "S", "seed of the slice placements", &seed);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads);
    args.option("json", 0, "FILE", "a copy of DIR/summary.json written to FILE as well", &json_path);
    bool quick_flag = false;
    args.flag("quick", "a small preset of every phase (60 iterations, level-3 template, fewer samples; tets of the first\n"
              "scan's template methods only)",
              &quick_flag);
    args.flag("force", "replace files in DIR that an earlier evaluate did not write", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    if (out_dir.empty()) throw UsageError("missing --out-dir DIR");
    if (placements < 1 || placements > 100) throw UsageError("--placements must be in 1..100");
    if (method.fit.iterations < 1 || method.fit.iterations > 100000) throw UsageError("--iterations must be in 1..100000");
    if (method.curve_every < 0) throw UsageError("--curve-every must be >= 0");
    if (method.hybrid_iterations < 0 || method.hybrid_iterations > 100000)
      throw UsageError("--hybrid-iterations must be in 0..100000");
    if (tet_scans < -1) throw UsageError("--tet-scans must be >= -1");
    if (threads < 0) throw UsageError("--threads must be >= 0");
    const std::optional<recon::train::Split> split = parse_split(split_text);
    const eval::TetSettings tet_settings = parse_tet_settings(tet_settings_text);
    const auto ablations = parse_ablations(ablation_text);
    std::vector<std::string> ablation_names;
    for (const auto& [name, path] : ablations) ablation_names.push_back(name);
    bool no_model = false;
    if (model_path.empty()) {  // the bundled model when there is one (recon/model_location.h)
      try {
        model_path = recon::find_model();
      } catch (const FileError&) {
        if (std::getenv("PELVIMESH_MODEL")) throw;  // a model named but missing is an error
        no_model = true;                            // said once the inputs are known to be good
      }
    }
    const std::vector<eval::MethodSpec> methods = eval::select_methods(methods_text, !model_path.empty(), ablation_names);

    // Outputs: the report files, declared (and checked) before any work. An earlier evaluate's
    // folder (it has cache/) has its own report files replaced; anything else needs --force.
    const bool own_folder = fs::is_directory(fs::path(out_dir) / "cache");
    std::vector<std::string> input_files{inputs[0]};
    if (!model_path.empty()) input_files.push_back(model_path);
    for (const auto& [name, path] : ablations) input_files.push_back(path);
    OutputSet outputs(force || own_folder ? Overwrite::allow : Overwrite::refuse, input_files);
    outputs.directory(out_dir, "--out-dir");
    for (const std::string& name : eval::report_file_names()) outputs.file((fs::path(out_dir) / name).string(), "--out-dir");
    if (!json_path.empty()) outputs.file(json_path, "--json", {".json"});

    const eval::CaseList cases = eval::load_cases(inputs[0], split);
    eval::Models models;
    if (!model_path.empty()) models.main = std::make_unique<recon::TrainedModel>(recon::load_trained_model(model_path));
    for (const auto& [name, path] : ablations)
      models.ablations[name] = std::make_unique<recon::TrainedModel>(recon::load_trained_model(path));

    eval::EvaluateOptions options;
    options.methods = methods;
    options.method = method;
    options.placements = placements;
    options.seed = seed;
    options.tet_settings = tet_settings;
    options.tet_scans = tet_scans;
    if (quick) options.tet_methods = {"cold", "network", "hybrid"};  // smoothed marching cubes: 10^5 tets each
    options.cache_dir = (fs::path(out_dir) / "cache").string();
    ThreadLimit limit(threads);

    const bool terminal = stderr_is_terminal();
    const auto t0 = std::chrono::steady_clock::now();
    if (no_model) std::cerr << "pelvimesh evaluate: no model given or bundled: the network rows are left out\n";
    std::fprintf(stderr, "pelvimesh evaluate: %zu scans, %d organs, %zu methods, %d placement(s)\n", cases.scans.size(),
                 cases.organ_count(), methods.size(), placements);
    const eval::Evaluation evaluation = eval::run_evaluation(cases, models, options, [&](const eval::Progress& p) {
      if (!terminal) return;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int computed = p.done - p.cached;
      const std::string eta =
          computed > 0 ? duration_text(elapsed / computed * (p.total - p.done)) : std::string("?");
      std::fprintf(stderr, "\r\033[Kevaluate: %d/%d rows (%d cached, %d failed)  ETA %s  %s", p.done, p.total, p.cached,
                   p.failed, eta.c_str(), p.last.c_str());
    });
    if (terminal) std::fprintf(stderr, "\r\033[K");
    int shown = 0;
    for (const eval::OrganResult& r : evaluation.rows)
      if (!r.ok() && shown++ < 20)
        std::cerr << "pelvimesh evaluate: " << r.scan << (r.placement ? " placement " + std::to_string(r.placement) : "") << " "
                  << r.organ << " " << r.method << ": failed: " << r.error << "\n";
    if (shown > 20) std::cerr << "pelvimesh evaluate: ... " << shown - 20 << " more failed rows (cases.csv)\n";
    if (evaluation.failed == static_cast<int>(evaluation.rows.size()))
      throw InputError(inputs[0] + ": every case failed (first: " + evaluation.rows.front().error + ")");

    // The report.
    std::ostringstream description;
    description << "Input: `" << cases.source << "` (" << cases.scans.size() << " scans, " << cases.organ_count()
                << " organs" << (split ? ", split " + split_text : fs::is_directory(inputs[0]) ? std::string(", split test") : std::string()) << "), "
                << placements << " slice placement(s); " << evaluation.rows.size() << " rows, " << evaluation.computed
                << " computed and " << evaluation.cached << " from the cache, " << evaluation.failed << " failed.\n\n"
                << "Command: `pelvimesh";
    for (int a = 1; a < argc; ++a) description << ' ' << argv[a];
    description << "`\n\nCold fit and hot refinement: " << method.fit.iterations << " iterations, template level "
                << method.fit.template_level << "; hybrid: " << method.hybrid_iterations << " iterations; network rows: "
                << (models.main ? models.main->name + " (" + models.main->checksum + ")" : std::string("no model given"));
    for (const auto& [name, m] : models.ablations) description << "; " << name << ": " << m->name << " (" << m->checksum << ")";
    description << ".\n\nMachine: " << cpu_model() << ", " << max_threads() << " worker thread(s); wall time of this run "
                << duration_text(evaluation.seconds) << " (times per organ are measured while rows run in parallel).";
    eval::ReportContext context;
    context.description = description.str();
    context.tet_settings = tet_settings;
    for (const eval::MethodSpec& m : methods)
      if (m.template_based()) context.score_methods.push_back(m.name);
    context.run["input"] = cases.source;
    context.run["scans"] = static_cast<int>(cases.scans.size());
    context.run["organs"] = cases.organ_count();
    context.run["placements"] = placements;
    context.run["rows"] = static_cast<int>(evaluation.rows.size());
    context.run["computed"] = evaluation.computed;
    context.run["cached"] = evaluation.cached;
    context.run["failed"] = evaluation.failed;
    context.run["seconds"] = evaluation.seconds;
    context.run["threads"] = max_threads();
    context.run["fit_iterations"] = method.fit.iterations;
    context.run["hybrid_iterations"] = method.hybrid_iterations;
    context.run["model"] = models.main ? models.main->name + " " + models.main->checksum : std::string();
    context.run["tet_settings"] = eval::tet_settings_name(tet_settings);
    context.run["tet_scans"] = tet_scans;
    for (const eval::ReportFile& f : eval::report_files(evaluation.rows, context)) {
      outputs.write((fs::path(out_dir) / f.name).string(), f.content);
      if (f.name == "summary.json" && !json_path.empty()) outputs.write(json_path, f.content);
    }
    outputs.commit();
    std::printf("pelvimesh evaluate: %zu rows (%d computed, %d cached, %d failed) in %s -> %s/tables.md\n",
                evaluation.rows.size(), evaluation.computed, evaluation.cached, evaluation.failed,
                duration_text(evaluation.seconds).c_str(), out_dir.c_str());
    return 0;
  });
}

}  // namespace pm::cli
