// Two-stage training of the hot-start network (paper §2.3-2.4, METHOD.md §3, §4, §8) on the one
// engine, reproducibly, on a few CPU cores.
//
//   1. samples     prepare_samples: inputs exactly as at inference, pseudo-labels (cached cold
//                  fits), augmented re-rasterisations, stage-2 targets (samples.h)
//   2. stage 1     eq. 3 (optim/losses/displacement_loss.h) between the predicted displacement
//                  and the pseudo-label's (both relative to the base shape, hot_start.h)
//   3. stage 2     the fit's objective (optim/objective.h, evaluate_objective) on the network's
//                  output vertices against each organ's make_fit_target target, backpropagated
//                  to the weights: the same code the cold fit minimises
// Supervision: full = stage 1 only, semi = stage 2 only, two_stage = 1 then 2 (paper Fig. 5);
// truth = stage 1 on labels from the true surfaces (LabelSource::truth, samples.h), an ablation
// for data with true surfaces (the paper's method never sees them).
// Each step: a batch of `batch` samples, one per tape, in parallel (ad::DataParallel), each
// loss weighted 1 / batch; Adam with a cosine schedule per stage (optim/schedule.h) and optional
// global-norm clipping. Every epoch visits each training organ once, in a permutation, with one
// of its variants (0 = its own mask) and, with probability unknown_organ_probability, the
// organ identity replaced by the unknown slot (organ-agnostic mode). All of an epoch's draws
// come from Rng(seed) split by (stage, epoch): nothing but the epoch number needs to be stored
// to resume. Validation after every validate_every epochs (and the last) on the val split
// (own masks, known organ): mean symmetric surface distance (geo::surface_distances) of the
// output to the pseudo-label and, when known, to the true surface, and the objective; the best
// weights by distance to the pseudo-labels are the result (the last ones without a val split).
// Stage 2 starts from stage 1's last weights with fresh Adam moments.
// Determinism: the same set, options and seed give the same model bytes whatever the thread
// count, and an interrupted run resumed from its checkpoint gives the bytes of an uninterrupted
// one (tested).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nn/model/model.h"
#include "recon/train/checkpoint.h"
#include "recon/train/samples.h"

namespace pm::recon::train {

enum class Supervision { full, semi, two_stage, truth };
const char* supervision_name(Supervision s);
Supervision parse_supervision(const std::string& text);  // InputError naming the text

struct TrainOptions {
  nn::ModelConfig model;          // num_organs is set from the data (organs + unknown)
  int template_level = 4;         // finest icosphere level (model.num_levels() levels below it)
  SampleOptions samples;          // inputs, pseudo-label fit, base, augmentation, cache
  Supervision supervision = Supervision::two_stage;
  int epochs_stage1 = 60, epochs_stage2 = 20;
  int batch = 8;                  // paper: 8
  double lr_stage1 = 1e-3, lr_stage2 = 2e-4;  // paper: 1e-4 (for 500 epochs on 4 GPUs)
  double lr_min_factor = 0.05;    // cosine schedule down to lr x this
  double clip_norm = 0;           // global gradient norm; 0: off
  double unknown_organ_probability = 0.2;  // METHOD.md §8
  optim::ObjectiveOptions objective = default_fit_objective();  // stage 2
  std::uint64_t seed = 0;         // model initialisation, epoch streams, augmentation
  int validate_every = 1;
  int val_distance_samples = 2000;  // per surface, for the validation distances

  // Run control (not part of the recipe).
  std::string checkpoint;          // written after every epoch when not empty
  std::string resume;              // a checkpoint of the same recipe and data to continue
  int stop_after_epochs = -1;      // >= 0: return after this many epochs of this call (tests)
  std::function<void(int done, int total)> on_prepare;           // cases prepared
  std::function<void(const EpochRecord&, int done, int total)> on_epoch;  // epochs
};

struct TrainResult {
  std::unique_ptr<nn::Model<float>> model;  // the chosen weights
  std::vector<std::string> organs;          // slot order (+ unknown)
  std::vector<EpochRecord> log;
  int best_stage = 0, best_epoch = 0;       // 0: no validation (the last weights)
  double best_score = -1;
  bool finished = false;                    // false when stopped by stop_after_epochs
  std::string recipe_key;
  int train_cases = 0, val_cases = 0, train_samples = 0;
  int pseudo_fitted = 0, pseudo_cached = 0, variants_skipped = 0;
  double prepare_seconds = 0, train_seconds = 0;
};

// The tiny recipe of `pelvimesh train --quick` (seconds on a few subjects, for tests): 256
// points, widths 8, icosphere level 3, 60-iteration pseudo-labels, 2 + 2 epochs, 1 variant.
TrainOptions quick_options();

// Throws InputError on a bad recipe or a set without training cases, what prepare_samples
// throws, and FileError for a checkpoint of another run.
TrainResult train(const TrainingSet& set, const TrainOptions& options);

// The info a trained model file carries for this run (hot_start.h).
TrainedModelInfo trained_model_info(const TrainResult& result, const TrainOptions& options);

}  // namespace pm::recon::train
