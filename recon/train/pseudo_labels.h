// Pseudo-labels (METHOD.md §4, §8): the cold fit of each training organ (recon::fit_template,
// FitOptions{} defaults: 1000 iterations) as template-ordered canonical vertices, cached on disk.
//
// Cache: one file per organ, DIR/<key>.pmpl (ad::save_parameters: tensor "canonical", #V x 3
// double, and JSON metadata: case, organ, frame, final terms, self-intersections, seconds).
// key = Hash64 of
//   the label map's voxels, dims and affine, the label;
//   every FitOptions field that changes a result and the InitialSurfaceOptions;
//   kPseudoLabelCode, a version string, and the fit fingerprint (fit_fingerprint: the bytes of
//   a tiny fit run by the current code, so a change to the fit's arithmetic changes every key).
// Bump rule: raise kPseudoLabelCode whenever the fit's results can change in a way the
// fingerprint does not exercise (untangling and polish of folded surfaces, coarse-to-fine
// bookkeeping, the initial surface of real masks) or the cache format changes.
// A file is written atomically once its fit is done, so an interrupted run keeps what it
// finished; a damaged cache file is refitted and replaced (counted in `refitted`).
// The canonical frame of a pseudo-label is its initial surface's (== make_organ_input's frame
// for the same surface options; tested).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/image.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/organ_input.h"
#include "recon/train/training_set.h"

namespace pm::recon::train {

inline constexpr const char* kPseudoLabelCode = "pelvimesh-pseudo-label/1";

struct PseudoLabelOptions {
  FitOptions fit;  // FitOptions{}: the fit's defaults
  InitialSurfaceOptions surface = default_organ_surface();  // the network input's (organ_input.h)
  std::string cache_dir;          // empty: no cache (fit every time)
};

struct PseudoLabel {
  geo::MatX3d canonical;  // #V x 3, template order, the organ's canonical frame
  geo::CanonicalFrame frame;
  FitLogRow final_terms;
  int self_intersections = 0;
  double seconds = 0;     // of the fit (0 when read from the cache)
  bool from_cache = false;
  std::string key;
};

// The bytes of a small deterministic fit with `options`' objective, schedule and surface
// (template level 2, 40 iterations, 500 target points) on a synthetic ellipsoid mask, hashed (hex).
std::string fit_fingerprint(const PseudoLabelOptions& options);

std::string pseudo_label_key(const geo::LabelMap& labels, int label, const PseudoLabelOptions& options,
                             const std::string& fingerprint);

// The cached pseudo-label of `key` when the cache holds a sound one (a damaged or stale file
// counts in `refitted`, may be null, and gives nothing).
std::optional<PseudoLabel> cached_pseudo_label(const std::string& key, const PseudoLabelOptions& options,
                                               int* refitted = nullptr);

// The cached pseudo-label of `key`, or the fit of `initial` stored under it. `id` names the case
// in the cache's metadata. `refitted` (may be null) is incremented when a damaged file is replaced.
PseudoLabel pseudo_label(const InitialSurface& initial, const std::string& key, const std::string& id,
                         const PseudoLabelOptions& options, int* refitted = nullptr);

// Progress: (done, total, from_cache) after each organ, serialised.
using PseudoLabelProgress = std::function<void(int done, int total, bool from_cache)>;

struct PseudoLabelRun {
  std::vector<PseudoLabel> labels;  // one per requested case, in order
  int fitted = 0, cached = 0, refitted = 0;
  double seconds = 0;  // wall
};

// Pseudo-labels of set.cases[cases[i]], in parallel over label maps (pm::parallel_for; each map is
// read once, its organs fitted in order). Throws what reading and initial_surface throw.
PseudoLabelRun make_pseudo_labels(const TrainingSet& set, const std::vector<int>& cases,
                                  const PseudoLabelOptions& options, const PseudoLabelProgress& progress = {});

}  // namespace pm::recon::train
