// Training samples: each organ case turned into what a training step reads, once per run.
//
// For a case (its label map read once per file) prepare_samples makes
//   variant 0   make_organ_input of the case's own mask (input seed = options.input.seed: the
//               same batch inference makes for that mask with that seed; tested)
//   variant v   (train split only, v = 1..augment.variants) make_organ_input of an augmented
//               re-rasterisation (augmentation.h) of the case's true surface (the pseudo-label's
//               surface when there is none), drawn from Rng(seed) split by the case id and v
// and for each: the network batch (organ slot filled in per step), its k-NN structure
// (prepare_batch), the base shape (hot_start.h), the pseudo-label as canonical template
// vertices (variant 0: the cached cold fit, pseudo_labels.h; variant v: the same world surface
// moved by the variant's map, in the variant's frame) and the stage-2 target
// (recon::make_fit_target of the variant's initial surface with the fit's options and
// Rng(fit.seed): for variant 0 the very target its pseudo-label was fitted to).
// Per case it also keeps the world surfaces validation compares with (truth, pseudo-label).
// Cache: with a cache folder every variant is stored in DIR/samples/<key>.pms (key: the
// pseudo-label's key and every option the variant depends on, kSampleCode; variant v does not
// depend on how many variants a run asks for) and read back bit for bit, so a second run skips
// the initial surfaces and re-rasterisations. Bump kSampleCode when
// the making of samples changes (organ input, augmentation, rasterisation, the fit target).
// Parallel over label maps (pm::parallel_for), each case's work in order: the same samples
// whatever the thread count. A variant whose re-rasterisation cannot be reconstructed (outside
// the field of view, empty mask) is skipped and counted.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "nn/model/point_batch.h"
#include "optim/objective.h"
#include "recon/hot_start.h"
#include "recon/train/augmentation.h"
#include "recon/train/pseudo_labels.h"
#include "recon/train/training_set.h"

namespace pm::recon::train {

inline constexpr const char* kSampleCode = "pelvimesh-training-sample/1";

// What stage 1's labels are: the pseudo-labels (the paper), or (an ablation, for cases with a
// true surface) the pseudo-label's vertices moved to their closest points on the true surface
// (moved by the variant's map for an augmented variant): the truth in template order.
enum class LabelSource { pseudo, truth };

struct SampleOptions {
  OrganInputOptions input;            // points per organ, initial surface, seed of variant 0
  PseudoLabelOptions pseudo;          // the fit (pseudo-labels and stage-2 targets), cache; its
                                      // surface is replaced by input.surface
  HotStartBase base = HotStartBase::cast;  // docs/training.md: the closest start measured
  int k = 16, cells_per_axis = 8;     // the model's graph (nn::ModelConfig)
  AugmentOptions augment;
  std::uint64_t seed = 0;             // augmentation streams
  LabelSource labels = LabelSource::pseudo;
};

struct Sample {
  int case_index = -1;  // into the TrainingSet's cases
  int variant = 0;
  int organ_slot = 0;   // the case's organ in the model's list
  nn::Batch batch;      // one cloud; batch.organ[0] is set per step (organ slot or unknown)
  nn::BatchStructure structure;
  geo::MatX3d base;     // #V x 3 canonical
  geo::MatX3d label;    // #V x 3 canonical pseudo-label (template order), or the truth label
  std::shared_ptr<const optim::Target> target;  // stage 2
  geo::CanonicalFrame frame;
};

struct CaseSurfaces {
  geo::Mesh truth;   // world mm; empty when unknown (and for a training case whose samples were cached)
  geo::Mesh pseudo;  // the pseudo-label, world mm
  PseudoLabel label;
};

struct PreparedSet {
  std::vector<Sample> samples;        // case order, variants in order
  std::vector<CaseSurfaces> cases;    // one per requested case, in request order
  std::vector<int> case_of_request;   // the TrainingSet index of each requested case
  int pseudo_fitted = 0, pseudo_cached = 0, pseudo_refitted = 0;  // pseudo-labels
  int variants_skipped = 0;
  int samples_cached = 0;  // cases whose samples were read from the cache
  double seconds = 0;
};

// (done, total) cases, serialised.
using PrepareProgress = std::function<void(int done, int total)>;

// `cases` index set.cases; `slots[i]` is the model slot of set.cases[cases[i]]. `template_sphere`
// is the template's finest level (#V x 3 unit sphere; its faces `template_faces`).
PreparedSet prepare_samples(const TrainingSet& set, const std::vector<int>& cases, const std::vector<int>& slots,
                            const geo::MatX3d& template_sphere, const geo::MatX3i& template_faces,
                            const SampleOptions& options, const PrepareProgress& progress = {});

}  // namespace pm::recon::train
