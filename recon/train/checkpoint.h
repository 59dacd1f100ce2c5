// Training checkpoints: everything a run needs to continue so that an interrupted and resumed
// run ends with the same bytes as an uninterrupted one (tested in test_trainer.cpp).
//
// One ad::save_parameters file (atomic): tensors "model/<name>", "adam_m/<name>", "adam_v/<name>"
// and, once validation has chosen one, "best/<name>", for every model parameter; JSON metadata
// with the recipe key (a hash of the recipe and the data, so a checkpoint only resumes its own
// run), the stage and epochs done, Adam's step count, the best score and where it was reached,
// and the epoch records so far. The random streams are not stored because they hold no state
// across epochs: every draw of an epoch comes from Rng(seed) split by (stage, epoch).
#pragma once

#include <string>
#include <vector>

#include "autodiff/tape.h"

namespace pm::recon::train {

struct EpochRecord {
  int stage = 1;        // 1 (eq. 3) or 2 (the objective)
  int epoch = 0;        // 1-based within the stage
  double train_loss = 0;
  double lr = 0;
  double val_pseudo_mm = -1;  // mean symmetric distance of the outputs to the pseudo-labels (-1: no val)
  double val_truth_mm = -1;   // ... to the true surfaces (-1: unknown)
  double val_objective = -1;  // mean objective total of the outputs (canonical units)
  bool best = false;          // the best validation score so far
  // Not part of the result (wall clock): kept for the log.
  double seconds = 0;
  double samples_per_second = 0;
};

struct Checkpoint {
  std::string recipe_key;
  int stage_index = 0;  // position in the run's list of stages
  int epochs_done = 0;  // in that stage
  long adam_steps = 0;
  std::vector<ad::Matrix<float>> weights, adam_m, adam_v, best;  // parameter order; best may be empty
  double best_score = 0;
  int best_stage = 0, best_epoch = 0;
  std::vector<EpochRecord> log;
};

void save_checkpoint(const std::string& path, const std::vector<std::string>& names, const Checkpoint& c);

// Throws FileError naming the file when it is missing, damaged, not a checkpoint, or its tensors
// do not match `names` (another architecture).
Checkpoint load_checkpoint(const std::string& path, const std::vector<std::string>& names);

}  // namespace pm::recon::train
