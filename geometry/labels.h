// Label maps (integer volumes, 0 = background) -> per-label statistics and binary masks.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/image.h"

namespace pm::geo {

struct LabelStat {
  std::int32_t label = 0;
  std::int64_t voxels = 0;
  double volume_ml = 0.0;  // voxels * voxel_volume (mm^3) / 1000
};

// One entry per label present, sorted by label; background 0 is excluded (negative labels are
// reported like any other). An all-background map gives an empty vector.
std::vector<LabelStat> label_stats(const LabelMap& labels);

// Mask (1 where labels == label, else 0), same dims and affine. An absent label gives an empty
// (all-zero) mask; callers that need the label to exist check label_stats.
Mask extract_label(const LabelMap& labels, std::int32_t label);

// Mask of the union of several labels (duplicates allowed; order irrelevant).
Mask extract_labels(const LabelMap& labels, const std::vector<std::int32_t>& wanted);

// Number of non-zero voxels of a mask.
std::int64_t count_foreground(const Mask& mask);

}  // namespace pm::geo
