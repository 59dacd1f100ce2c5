// pelvimesh train: pseudo-labels and two-stage training of the hot-start network
// (recon/train/trainer.h, docs/training.md).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/output_set.h"
#include "common/parallel.h"
#include "recon/cli/args.h"
#include "recon/cli/outputs.h"
#include "recon/hot_start.h"
#include "recon/train/trainer.h"

namespace pm::cli {

namespace {

namespace fs = std::filesystem;
using recon::train::EpochRecord;

std::string duration_text(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%lds", s);
  return buf;
}

std::string log_csv(const std::vector<EpochRecord>& log) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "stage,epoch,train_loss,lr,val_pseudo_mm,val_truth_mm,val_objective,best,seconds,samples_per_second\n";
  auto opt = [](double v) { return v < 0 ? std::string() : std::to_string(v); };
  for (const auto& r : log)
    csv << r.stage << ',' << r.epoch << ',' << r.train_loss << ',' << r.lr << ',' << opt(r.val_pseudo_mm) << ','
        << opt(r.val_truth_mm) << ',' << opt(r.val_objective) << ',' << (r.best ? 1 : 0) << ',' << r.seconds << ','
        << r.samples_per_second << '\n';
  return csv.str();
}

Json recipe_json(const recon::train::TrainOptions& o) {
  Json j = Json::object();
  Json model = Json::object();  // the architecture's key=value lines
  std::stringstream lines(nn::to_string(o.model));
  for (std::string line; std::getline(lines, line);)
    if (const auto eq = line.find('='); eq != std::string::npos && line.substr(0, eq) != "format")
      model[line.substr(0, eq)] = line.substr(eq + 1);
  j["model"] = model;
  j["template_level"] = o.template_level;
  j["supervision"] = recon::train::supervision_name(o.supervision);
  j["base"] = recon::base_name(o.samples.base);
  j["epochs_stage1"] = o.epochs_stage1;
  j["epochs_stage2"] = o.epochs_stage2;
  j["batch"] = o.batch;
  j["lr_stage1"] = o.lr_stage1;
  j["lr_stage2"] = o.lr_stage2;
  j["lr_min_factor"] = o.lr_min_factor;
  j["unknown_organ_probability"] = o.unknown_organ_probability;
  j["points"] = o.samples.input.points;
  j["augment_variants"] = o.samples.augment.variants;
  j["pseudo_label_iterations"] = o.samples.pseudo.fit.iterations;
  j["seed"] = o.seed;
  return j;
}

// The command line without the options that cannot change the model (outputs, threads, resuming),
// so that the model file's provenance, and with it its bytes, depends only on what was trained.
std::string provenance_command(int argc, char** argv) {
  static const char* const without_value[] = {"--force"};
  static const char* const with_value[] = {"-o", "--output", "--threads", "--resume", "--checkpoint", "--log", "--json"};
  std::string command = "pelvimesh";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    bool skip = false;
    for (const char* o : without_value) skip = skip || a == o;
    for (const char* o : with_value) {
      if (a == o) {
        skip = true;
        ++i;  // and its value
      } else if (a.rfind(std::string(o) + "=", 0) == 0) {
        skip = true;
      }
    }
    if (!skip) command += " " + a;
  }
  return command;
}

}  // namespace

int run_train(int argc, char** argv) {
  return run_guarded("train", [&] {
    std::vector<std::string> inputs;
    std::string output, cache, resume, checkpoint, log_path, json_path, supervision, conv, base;
    int epochs1 = -1, epochs2 = -1, threads = 0, augment = -1, batch = -1;
    double lr1 = -1, lr2 = -1;
    std::uint64_t seed = 0;
    bool quick = false, pseudo_only = false, force = false;
    ArgParser args("train",
                   "Trains the hot-start network (paper §2.3-2.4): pseudo-labels by the cold fit of every training\n"
                   "organ (cached), then stage 1 (eq. 3 against the pseudo-labels) and stage 2 (the fit's objective on\n"
                   "the network's output). Input: a `pelvimesh phantom` cohort folder (its split decides train/val/\n"
                   "test) or a manifest CSV with the columns mask,label,organ[,truth_surface][,split] (paths relative\n"
                   "to the CSV). See docs/training.md.");
    args.positional("COHORT_DIR|MANIFEST.csv", "training data", &inputs);
    args.option("output", 'o', "MODEL", "the trained model (.pmw)", &output);
    const recon::train::TrainOptions defaults{}, quick_recipe = recon::train::quick_options();
    const auto both = [&](int normal, int tiny) {
      return " (default " + std::to_string(normal) + "; --quick " + std::to_string(tiny) + ")";
    };
    args.option("epochs-stage1", 0, "N", "epochs of stage 1" + both(defaults.epochs_stage1, quick_recipe.epochs_stage1),
                &epochs1, Range::at_least(0));
    args.option("epochs-stage2", 0, "N", "epochs of stage 2" + both(defaults.epochs_stage2, quick_recipe.epochs_stage2),
                &epochs2, Range::at_least(0));
    args.option("supervision", 0, "MODE", "full (stage 1), semi (stage 2), two-stage (default), or truth (stage 1 on the true surfaces: an ablation)", &supervision);
    args.option("conv", 0, "KIND", "geoconv (default) or 1dconv (the paper's Table 2 ablation)", &conv);
    args.option("base", 0, "SHAPE", "what the displacement is relative to: cast (default: the ellipsoid cast onto the initial surface from its centroid), ellipsoid (its principal-axes ellipsoid) or sphere (the paper)",
                &base);
    args.option("augment", 0, "N", "augmented re-rasterisations per training organ, 0: off" +
                                             both(defaults.samples.augment.variants, quick_recipe.samples.augment.variants),
                &augment, Range::at_least(0));
    args.option("batch", 0, "B", "samples per step (default " + std::to_string(defaults.batch) + ")", &batch,
                Range::at_least(1));
    args.option("lr-stage1", 0, "RATE", "Adam learning rate of stage 1 (default " + number_text(defaults.lr_stage1) + ")", &lr1,
                Range::positive());
    args.option("lr-stage2", 0, "RATE", "Adam learning rate of stage 2 (default " + number_text(defaults.lr_stage2) + ")", &lr2,
                Range::positive());
    args.option("cache", 0, "DIR", "pseudo-label cache (default: pseudo_labels/ beside the input)", &cache);
    args.option("checkpoint", 0, "FILE", "checkpoint written after every epoch (default MODEL.ckpt)", &checkpoint);
    args.option("resume", 0, "CHECKPOINT", "continue an interrupted run of the same command", &resume);
    args.flag("quick", "a tiny recipe that runs in seconds (tests)", &quick);
    args.flag("pseudo-labels-only", "make (or reuse) the pseudo-labels and stop", &pseudo_only);
    args.option("seed", 0, "S", "seed of the initialisation, the epochs and the augmentation", &seed);
    args.option("threads", 0, "N", "worker threads (0: all cores); the model does not depend on it", &threads,
                Range::at_least(0));
    args.option("log", 0, "FILE", "per-epoch log as CSV", &log_path);
    args.option("json", 0, "FILE", "JSON summary", &json_path);
    args.flag("force", "replace existing outputs", &force);
    if (!args.parse(argc, argv, 2)) return 0;
    const std::string& input = inputs[0];

    recon::train::TrainOptions options = quick ? recon::train::quick_options() : recon::train::TrainOptions{};
    if (epochs1 >= 0) options.epochs_stage1 = epochs1;
    if (epochs2 >= 0) options.epochs_stage2 = epochs2;
    if (augment >= 0) options.samples.augment.variants = augment;
    if (batch != -1) options.batch = batch;
    if (lr1 != -1) options.lr_stage1 = lr1;
    if (lr2 != -1) options.lr_stage2 = lr2;
    if (!(options.lr_stage1 > 0) || !(options.lr_stage2 > 0)) throw UsageError("learning rates must be > 0");
    try {
      if (!supervision.empty()) options.supervision = recon::train::parse_supervision(supervision);
      if (!base.empty()) options.samples.base = recon::parse_base(base);
    } catch (const InputError& e) {
      throw UsageError(e.what());
    }
    if (conv == "1dconv") options.model.conv = nn::VertexConv::pointwise;
    else if (!conv.empty() && conv != "geoconv") throw UsageError("--conv: expected geoconv or 1dconv, got '" + conv + "'");
    options.seed = seed;
    options.samples.seed = seed;
    if (!pseudo_only && output.empty()) throw UsageError("missing -o MODEL (see pelvimesh train --help)");
    const bool is_dir = fs::is_directory(input);
    if (cache.empty())
      cache = ((is_dir ? fs::path(input) : fs::path(input).parent_path()) / "pseudo_labels").string();
    options.samples.pseudo.cache_dir = cache;
    options.samples.pseudo.fit.template_level = options.template_level;
    options.samples.pseudo.surface = options.samples.input.surface;
    ThreadLimit limit(threads);
    const bool terminal = stderr_is_terminal();
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

    const recon::train::TrainingSet set = recon::train::read_training_set(input);
    auto prepare_progress = [&](int done, int total) {
      if (!terminal) return;
      const double t = elapsed();
      std::fprintf(stderr, "\rpelvimesh train: organs %d/%d  %.1f s  ETA %s   ", done, total, t,
                   duration_text(t / done * (total - done)).c_str());
      if (done == total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    };

    if (pseudo_only) {
      OutputSet outputs(force ? Overwrite::allow : Overwrite::refuse, {input});
      if (!json_path.empty()) outputs.file(json_path, "--json", {".json"});
      std::vector<int> cases = set.indices(recon::train::Split::train);
      const std::vector<int> val = set.indices(recon::train::Split::val);
      cases.insert(cases.end(), val.begin(), val.end());
      if (cases.empty()) throw FileError(input, "no train or val cases");
      const recon::train::PseudoLabelRun run = recon::train::make_pseudo_labels(
          set, cases, options.samples.pseudo,
          [&](int done, int total, bool) { prepare_progress(done, total); });
      std::printf("pseudo-labels: %zu organs (%d fitted, %d from the cache, %d damaged files refitted) in %s: %s\n",
                  cases.size(), run.fitted, run.cached, run.refitted, cache.c_str(), duration_text(run.seconds).c_str());
      if (!json_path.empty()) {
        Json j = Json::object();
        j["input"] = input;
        j["cache"] = cache;
        j["organs"] = static_cast<int>(cases.size());
        j["fitted"] = run.fitted;
        j["cached"] = run.cached;
        j["refitted"] = run.refitted;
        j["seconds"] = run.seconds;
        outputs.write(json_path, j.dump(2) + "\n");
      }
      outputs.commit();
      return 0;
    }

    OutputSet outputs(force ? Overwrite::allow : Overwrite::refuse, {input});
    outputs.file(output, "-o", {".pmw"});
    if (!log_path.empty()) outputs.file(log_path, "--log", {".csv"});
    if (!json_path.empty()) outputs.file(json_path, "--json", {".json"});
    if (checkpoint.empty()) checkpoint = output + ".ckpt";
    if (!resume.empty()) {
      if (!fs::exists(resume)) throw FileError(resume, "no such checkpoint");
      outputs.input(resume);
    }
    const bool own_checkpoint = !resume.empty() && fs::exists(checkpoint) && fs::equivalent(resume, checkpoint);
    if (fs::exists(checkpoint) && !own_checkpoint && !force)
      throw FileError(checkpoint, "already exists (use --force to replace it, or --resume it)");
    options.checkpoint = checkpoint;
    options.resume = resume;
    options.on_prepare = prepare_progress;
    double training_started = -1;
    options.on_epoch = [&](const EpochRecord& r, int done, int total) {
      if (!terminal) return;
      if (training_started < 0) training_started = elapsed() - r.seconds;
      const double t = elapsed() - training_started;
      char val[64] = "";
      if (r.val_pseudo_mm >= 0) std::snprintf(val, sizeof val, "  val %.3f mm%s", r.val_pseudo_mm, r.best ? "*" : "");
      std::fprintf(stderr, "\rpelvimesh train: stage %d epoch %d  (%d/%d)  loss %.5g%s  %.1f samples/s  ETA %s     ",
                   r.stage, r.epoch, done, total, r.train_loss, val, r.samples_per_second,
                   duration_text(t / std::max(1, done) * (total - done)).c_str());
      if (done == total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    };

    recon::train::TrainResult result = recon::train::train(set, options);
    recon::TrainedModelInfo info = recon::train::trained_model_info(result, options);
    info.version = std::string(PELVIMESH_VERSION) + " (" + recon::train::kPseudoLabelCode + ")";
    info.provenance = provenance_command(argc, argv) + "; " + info.provenance;
    outputs.write_with(output, [&](const std::string& tmp) { recon::save_trained_model(tmp, *result.model, info); });
    if (!log_path.empty()) outputs.write(log_path, log_csv(result.log));
    const double wall = elapsed();
    if (!json_path.empty()) {
      Json j = Json::object();
      j["input"] = input;
      j["output"] = output;
      Json organs = Json::array();
      for (const auto& o : result.organs) organs.push_back(o);
      j["organs"] = organs;
      j["recipe"] = recipe_json(options);
      j["recipe_key"] = result.recipe_key;
      j["train_cases"] = result.train_cases;
      j["val_cases"] = result.val_cases;
      j["train_samples"] = result.train_samples;
      j["pseudo_labels_fitted"] = result.pseudo_fitted;
      j["pseudo_labels_cached"] = result.pseudo_cached;
      j["variants_skipped"] = result.variants_skipped;
      j["best_stage"] = result.best_stage;
      j["best_epoch"] = result.best_epoch;
      j["best_val_pseudo_mm"] = result.best_score;
      if (!result.log.empty()) {
        const EpochRecord& last = result.log.back();
        j["last_train_loss"] = last.train_loss;
        j["last_val_pseudo_mm"] = last.val_pseudo_mm;
        j["last_val_truth_mm"] = last.val_truth_mm;
      }
      j["parameters"] = static_cast<std::int64_t>(result.model->parameter_count());
      j["prepare_seconds"] = result.prepare_seconds;
      j["train_seconds"] = result.train_seconds;
      j["wall_seconds"] = wall;
      j["threads"] = max_threads();
      outputs.write(json_path, j.dump(2) + "\n");
    }
    outputs.commit();
    std::printf("%s: %zu organs (+ unknown), %zu parameters, %d training organs (%d samples), %d val; best %s; %s\n",
                output.c_str(), result.organs.size(), result.model->parameter_count(), result.train_cases,
                result.train_samples, result.val_cases,
                result.best_stage > 0 ? ("stage " + std::to_string(result.best_stage) + " epoch " +
                                         std::to_string(result.best_epoch) + ", " + std::to_string(result.best_score) +
                                         " mm to the pseudo-labels")
                                            .c_str()
                                      : "the last epoch (no val split)",
                duration_text(wall).c_str());
    return 0;
  });
}

}  // namespace pm::cli
