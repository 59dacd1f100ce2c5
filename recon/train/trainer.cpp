#include "recon/train/trainer.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "autodiff/data_parallel.h"
#include "common/error.h"
#include "common/hash.h"
#include "geometry/icosphere.h"
#include "geometry/metrics.h"
#include "nn/model/model_config.h"
#include "optim/losses/displacement_loss.h"
#include "optim/optimizer.h"
#include "optim/schedule.h"

namespace pm::recon::train {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void validate_options(const TrainOptions& o) {
  if (o.epochs_stage1 < 0 || o.epochs_stage2 < 0) throw InputError("train: epochs must be >= 0");
  if (o.batch < 1) throw InputError("train: the batch size must be >= 1");
  if (!(o.lr_stage1 > 0) || !(o.lr_stage2 > 0)) throw InputError("train: learning rates must be > 0");
  if (!(o.lr_min_factor >= 0 && o.lr_min_factor <= 1)) throw InputError("train: lr_min_factor must be in [0, 1]");
  if (!(o.unknown_organ_probability >= 0 && o.unknown_organ_probability <= 1))
    throw InputError("train: the unknown-organ probability must be in [0, 1]");
  if (o.validate_every < 1) throw InputError("train: validate_every must be >= 1");
  if (o.template_level < 1 || o.template_level > 6) throw InputError("train: the template level must be 1..6");
  if (o.samples.augment.variants < 0) throw InputError("train: augmentation variants must be >= 0");
}

std::vector<int> stages_of(const TrainOptions& o) {
  switch (o.supervision) {
    case Supervision::full:
    case Supervision::truth: return {1};
    case Supervision::semi: return {2};
    default: return {1, 2};
  }
}

std::string recipe_key(const TrainOptions& o, const nn::ModelConfig& config, const TrainingSet& set,
                       const PreparedSet& prepared) {
  Hash64 h;
  h.add("pelvimesh-train/1");
  h.add(nn::to_string(config));
  h.add(o.template_level);
  h.add(static_cast<int>(o.supervision));
  h.add(o.epochs_stage1);
  h.add(o.epochs_stage2);
  h.add(o.batch);
  for (double x : {o.lr_stage1, o.lr_stage2, o.lr_min_factor, o.clip_norm, o.unknown_organ_probability}) h.add(x);
  const optim::ObjectiveWeights& w = o.objective.weights;
  for (double x : {w.chamfer, w.edge, w.laplacian, w.normal, w.normal_consistency, w.edge_length, w.laplacian_norm,
                   w.exclusion})
    h.add(x);
  h.add(o.objective.mesh_samples);
  h.add(o.objective.target_samples);
  h.add(static_cast<std::uint64_t>(o.seed));
  h.add(o.validate_every);
  h.add(o.val_distance_samples);
  const SampleOptions& s = o.samples;
  h.add(static_cast<int>(s.base));
  h.add(static_cast<int>(o.supervision == Supervision::truth ? LabelSource::truth : s.labels));
  h.add(s.input.points);
  h.add(static_cast<std::uint64_t>(s.input.seed));
  h.add(static_cast<std::uint64_t>(s.seed));
  const AugmentOptions& a = s.augment;
  h.add(a.variants);
  for (double x : {a.max_rotation_deg, a.max_scaling, a.max_tilt_deg, a.mri.fov_mm, a.mri.slice_spacing_mm}) h.add(x);
  h.add(a.supersample);
  for (std::size_t i = 0; i < prepared.cases.size(); ++i) {
    const TrainingCase& c = set.cases[static_cast<std::size_t>(prepared.case_of_request[i])];
    h.add(c.id);
    h.add(c.organ);
    h.add(static_cast<int>(c.split));
    h.add(prepared.cases[i].label.key);  // the mask, label, fit and fit code
  }
  return h.hex();
}

std::vector<ad::Matrix<float>> weights_of(const std::vector<ad::Parameter<float>*>& params) {
  std::vector<ad::Matrix<float>> w;
  for (const auto* p : params) w.push_back(p->value);
  return w;
}

void set_weights(const std::vector<ad::Parameter<float>*>& params, const std::vector<ad::Matrix<float>>& w) {
  PELVIMESH_ASSERT(w.size() == params.size());
  for (std::size_t k = 0; k < params.size(); ++k) params[k]->value = w[k];
}

// One epoch's draws: the order of the training cases, the variant and organ slot of each.
struct EpochPlan {
  std::vector<int> order;        // positions into the training cases
  std::vector<int> variant;      // index into that case's samples
  std::vector<bool> unknown;
  std::vector<std::uint64_t> seed;  // per position, for stage 2's mesh samples
};

EpochPlan plan_epoch(std::uint64_t seed, int stage, int epoch, const std::vector<std::vector<int>>& samples_of_case,
                     double unknown_probability) {
  Rng rng = Rng(seed).split(static_cast<std::uint64_t>(stage) * 1000003ULL + static_cast<std::uint64_t>(epoch));
  const int n = static_cast<int>(samples_of_case.size());
  EpochPlan p;
  p.order.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) p.order[static_cast<std::size_t>(i)] = i;
  for (int i = n - 1; i > 0; --i)  // Fisher-Yates
    std::swap(p.order[static_cast<std::size_t>(i)], p.order[rng.below(static_cast<std::uint64_t>(i) + 1)]);
  for (int i = 0; i < n; ++i) {
    const auto& options = samples_of_case[static_cast<std::size_t>(p.order[static_cast<std::size_t>(i)])];
    p.variant.push_back(static_cast<int>(rng.below(options.size())));
    p.unknown.push_back(rng.uniform() < unknown_probability);
    p.seed.push_back(rng.next_u64());
  }
  return p;
}

}  // namespace

const char* supervision_name(Supervision s) {
  switch (s) {
    case Supervision::full: return "full";
    case Supervision::semi: return "semi";
    case Supervision::truth: return "truth";
    default: return "two-stage";
  }
}

Supervision parse_supervision(const std::string& text) {
  if (text == "full") return Supervision::full;
  if (text == "semi") return Supervision::semi;
  if (text == "two-stage") return Supervision::two_stage;
  if (text == "truth") return Supervision::truth;
  throw InputError("supervision: expected full, semi, two-stage or truth, got '" + text + "'");
}

TrainOptions quick_options() {
  TrainOptions o;
  o.model.k = 8;
  o.model.cells_per_axis = 4;
  o.model.point_width = o.model.template_width = 8;
  o.model.unet_widths = {8, 12, 16};
  o.template_level = 3;
  o.samples.input.points = 256;
  o.samples.pseudo.fit.iterations = 60;
  o.samples.pseudo.fit.target_points = 1000;
  o.samples.pseudo.fit.objective.mesh_samples = 1000;
  o.samples.pseudo.fit.polish_iterations = 10;
  o.samples.augment.variants = 1;
  o.samples.augment.supersample = 1;
  o.objective.mesh_samples = 1000;
  o.epochs_stage1 = 2;
  o.epochs_stage2 = 2;
  o.batch = 4;
  o.val_distance_samples = 500;
  return o;
}

TrainResult train(const TrainingSet& set, const TrainOptions& o) {
  validate_options(o);
  TrainResult result;
  result.organs = set.organs;
  nn::ModelConfig config = o.model;
  config.num_organs = static_cast<int>(set.organs.size()) + 1;
  nn::validate(config);
  const nn::TemplateHierarchy hierarchy = nn::icosphere_template(o.template_level, config.num_levels());
  const geo::MatX3d sphere = hierarchy.levels.front().V;
  const geo::MatX3i faces = geo::icosphere_hierarchy(o.template_level).levels[static_cast<std::size_t>(o.template_level)].F;

  const std::vector<int> train_cases = set.indices(Split::train), val_cases = set.indices(Split::val);
  if (train_cases.empty()) throw InputError(set.source + ": no training cases");
  std::vector<int> cases = train_cases, slots;
  cases.insert(cases.end(), val_cases.begin(), val_cases.end());
  for (int c : cases) {
    const std::string& organ = set.cases[static_cast<std::size_t>(c)].organ;
    slots.push_back(static_cast<int>(std::find(set.organs.begin(), set.organs.end(), organ) - set.organs.begin()));
  }
  SampleOptions sample_options = o.samples;
  sample_options.k = config.k;
  sample_options.cells_per_axis = config.cells_per_axis;
  sample_options.pseudo.fit.template_level = o.template_level;
  if (o.supervision == Supervision::truth) sample_options.labels = LabelSource::truth;
  const PreparedSet prepared = prepare_samples(set, cases, slots, sphere, faces, sample_options, o.on_prepare);
  result.train_cases = static_cast<int>(train_cases.size());
  result.val_cases = static_cast<int>(val_cases.size());
  result.pseudo_fitted = prepared.pseudo_fitted;
  result.pseudo_cached = prepared.pseudo_cached;
  result.variants_skipped = prepared.variants_skipped;
  result.prepare_seconds = prepared.seconds;
  result.recipe_key = recipe_key(o, config, set, prepared);

  // Samples by requested case: training cases first (all variants), then the val cases (own masks).
  std::vector<std::vector<int>> samples_of_case(cases.size());
  {
    std::size_t request = 0;
    for (std::size_t s = 0; s < prepared.samples.size(); ++s) {
      while (prepared.samples[s].case_index != cases[request]) ++request;
      samples_of_case[request].push_back(static_cast<int>(s));
    }
  }
  const std::vector<std::vector<int>> train_samples(samples_of_case.begin(),
                                                    samples_of_case.begin() + static_cast<std::ptrdiff_t>(train_cases.size()));
  for (const auto& v : train_samples) result.train_samples += static_cast<int>(v.size());
  std::vector<int> val_samples;  // variant 0 of each val case, and its position in `cases`
  std::vector<std::size_t> val_request;
  for (std::size_t r = train_cases.size(); r < cases.size(); ++r) {
    val_samples.push_back(samples_of_case[r].front());
    val_request.push_back(r);
  }

  auto model = std::make_unique<nn::Model<float>>(config, hierarchy, o.seed);
  const std::vector<ad::Parameter<float>*> params = model->parameters();
  std::vector<std::string> names;
  for (const auto* p : params) names.push_back(p->name);
  const std::vector<int> stages = stages_of(o);
  Checkpoint state;
  state.recipe_key = result.recipe_key;
  bool resuming = false;
  if (!o.resume.empty()) {
    state = load_checkpoint(o.resume, names);
    if (state.recipe_key != result.recipe_key)
      throw FileError(o.resume, "checkpoint of another recipe or data set (recipe key " + state.recipe_key +
                                    ", this run " + result.recipe_key + ")");
    if (state.stage_index < 0 || state.stage_index > static_cast<int>(stages.size()))
      throw FileError(o.resume, "checkpoint stage out of range");
    set_weights(params, state.weights);
    resuming = true;
  }
  const optim::MeshStructure mesh = optim::MeshStructure::from_faces(faces, static_cast<int>(sphere.rows()));
  ad::DataParallel<float> parallel(params);
  const auto t_train = Clock::now();
  int epochs_this_call = 0;
  int total_epochs = 0, epochs_before = 0;
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const int e = stages[k] == 1 ? o.epochs_stage1 : o.epochs_stage2;
    total_epochs += e;
    if (static_cast<int>(k) < state.stage_index) epochs_before += e;
  }
  epochs_before += state.epochs_done;

  auto validate = [&](EpochRecord& record) {
    const int n = static_cast<int>(val_samples.size());
    std::vector<geo::MatX3d> outputs(static_cast<std::size_t>(n));
    std::vector<double> objective(static_cast<std::size_t>(n), 0.0);
    parallel.evaluate(n, [&](ad::Tape<float>& tape, int j) {
      const Sample& s = prepared.samples[static_cast<std::size_t>(val_samples[static_cast<std::size_t>(j)])];
      const ad::Tensor<float> V = predicted_vertices(*model, tape, s.batch, s.structure, s.base);
      Rng rng(static_cast<std::uint64_t>(j) + 1);
      objective[static_cast<std::size_t>(j)] = optim::evaluate_objective(V, mesh, *s.target, o.objective, rng).total.item();
      outputs[static_cast<std::size_t>(j)] = V.value().cast<double>();
    });
    double pseudo = 0, truth = 0, obj = 0;
    int with_truth = 0;
    for (int j = 0; j < n; ++j) {
      const Sample& s = prepared.samples[static_cast<std::size_t>(val_samples[static_cast<std::size_t>(j)])];
      const CaseSurfaces& surfaces = prepared.cases[val_request[static_cast<std::size_t>(j)]];
      const geo::Mesh out{s.frame.to_world(outputs[static_cast<std::size_t>(j)]), faces};
      Rng rng(static_cast<std::uint64_t>(j) + 1);
      pseudo += geo::surface_distances(out, surfaces.pseudo, o.val_distance_samples, rng).mean_symmetric;
      if (surfaces.truth.F.rows() > 0) {
        truth += geo::surface_distances(out, surfaces.truth, o.val_distance_samples, rng).mean_symmetric;
        ++with_truth;
      }
      obj += objective[static_cast<std::size_t>(j)];
    }
    record.val_pseudo_mm = pseudo / n;
    record.val_truth_mm = with_truth == n ? truth / n : -1;
    record.val_objective = obj / n;
  };

  bool stopped = false;
  for (std::size_t si = static_cast<std::size_t>(state.stage_index); si < stages.size() && !stopped; ++si) {
    const int stage = stages[si];
    const int epochs = stage == 1 ? o.epochs_stage1 : o.epochs_stage2;
    const double lr = stage == 1 ? o.lr_stage1 : o.lr_stage2;
    optim::Adam<float> adam(params, optim::AdamOptions{.lr = lr});
    const int first_epoch = resuming ? state.epochs_done + 1 : 1;
    if (resuming && state.epochs_done > 0) adam.set_state({state.adam_m, state.adam_v, state.adam_steps});
    resuming = false;
    const int n = static_cast<int>(train_samples.size());
    const long steps_per_epoch = (n + o.batch - 1) / o.batch;
    const optim::CosineSchedule schedule{lr, lr * o.lr_min_factor, steps_per_epoch * epochs, 0};
    for (int epoch = first_epoch; epoch <= epochs; ++epoch) {
      const auto t_epoch = Clock::now();
      const EpochPlan plan = plan_epoch(o.seed, stage, epoch, train_samples, o.unknown_organ_probability);
      double loss_sum = 0;
      for (int begin = 0; begin < n; begin += o.batch) {
        const int b = std::min(o.batch, n - begin);
        const float weight = 1.0f / static_cast<float>(b);
        adam.zero_grad();
        const std::vector<double> losses = parallel.accumulate(b, [&](ad::Tape<float>& tape, int j) {
          const auto pos = static_cast<std::size_t>(begin + j);
          const int case_position = plan.order[pos];
          const Sample& s = prepared.samples[static_cast<std::size_t>(
              train_samples[static_cast<std::size_t>(case_position)][static_cast<std::size_t>(plan.variant[pos])])];
          nn::Batch batch = s.batch;
          batch.organ = {plan.unknown[pos] ? config.num_organs - 1 : s.organ_slot};
          if (stage == 1) {
            const ad::Tensor<float> d_hat = model->forward(tape, batch, s.structure);
            const ad::Tensor<float> d = tape.constant((s.label - s.base).cast<float>());
            return ad::mul(optim::displacement_loss(d_hat, d), weight);
          }
          const ad::Tensor<float> V = predicted_vertices(*model, tape, batch, s.structure, s.base);
          Rng rng(plan.seed[pos]);
          return ad::mul(optim::evaluate_objective(V, mesh, *s.target, o.objective, rng).total, weight);
        });
        for (double l : losses) loss_sum += l / weight;
        if (o.clip_norm > 0) optim::clip_grad_norm(params, o.clip_norm);
        adam.set_lr(schedule(adam.steps_taken()));
        adam.step();
      }
      EpochRecord record;
      record.stage = stage;
      record.epoch = epoch;
      record.train_loss = loss_sum / n;
      record.lr = adam.lr();
      if (!val_samples.empty() && (epoch % o.validate_every == 0 || epoch == epochs)) {
        validate(record);
        if (state.best.empty() || record.val_pseudo_mm < state.best_score) {
          state.best = weights_of(params);
          state.best_score = record.val_pseudo_mm;
          state.best_stage = stage;
          state.best_epoch = epoch;
          record.best = true;
        }
      }
      record.seconds = seconds_since(t_epoch);
      record.samples_per_second = n / std::max(record.seconds, 1e-9);
      state.log.push_back(record);
      state.stage_index = static_cast<int>(si);
      state.epochs_done = epoch;
      if (epoch == epochs) {  // the stage is done: the next starts fresh
        state.stage_index = static_cast<int>(si) + 1;
        state.epochs_done = 0;
      }
      if (!o.checkpoint.empty()) {
        const auto adam_state = adam.state();
        state.weights = weights_of(params);
        state.adam_m = adam_state.m;
        state.adam_v = adam_state.v;
        state.adam_steps = adam_state.t;
        save_checkpoint(o.checkpoint, names, state);
      }
      ++epochs_this_call;
      if (o.on_epoch) o.on_epoch(record, epochs_before + epochs_this_call, total_epochs);
      if (o.stop_after_epochs >= 0 && epochs_this_call >= o.stop_after_epochs && epochs_before + epochs_this_call < total_epochs) {
        stopped = true;
        break;
      }
    }
  }
  result.finished = !stopped;
  result.log = state.log;
  if (!state.best.empty() && !stopped) {
    set_weights(params, state.best);
    result.best_stage = state.best_stage;
    result.best_epoch = state.best_epoch;
    result.best_score = state.best_score;
  }
  result.train_seconds = seconds_since(t_train);
  result.model = std::move(model);
  return result;
}

TrainedModelInfo trained_model_info(const TrainResult& result, const TrainOptions& o) {
  TrainedModelInfo info;
  info.organs = result.organs;
  info.base = o.samples.base;
  info.points = o.samples.input.points;
  info.surface = o.samples.input.surface.method;
  info.template_level = o.template_level;
  info.name = "pelvimesh hot start";
  std::ostringstream p;
  p << "supervision=" << supervision_name(o.supervision) << " epochs=" << o.epochs_stage1 << "+" << o.epochs_stage2
    << " seed=" << o.seed << " train_cases=" << result.train_cases << " val_cases=" << result.val_cases
    << " augment_variants=" << o.samples.augment.variants << " recipe_key=" << result.recipe_key;
  if (result.best_stage > 0) p << " best=stage" << result.best_stage << "/epoch" << result.best_epoch;
  info.provenance = p.str();
  return info;
}

}  // namespace pm::recon::train
