#include "geometry/labels.h"

#include <algorithm>
#include <map>

#include <Eigen/Dense>  // Volume::voxel_volume needs determinant(); image.h includes only Eigen/Core

namespace pm::geo {

std::vector<LabelStat> label_stats(const LabelMap& labels) {
  std::map<std::int32_t, std::int64_t> counts;  // ordered: the output is sorted by label
  // Runs of equal labels are common (organs are contiguous along i), so count runs, not voxels.
  const auto& d = labels.data;
  for (std::size_t v = 0; v < d.size();) {
    std::size_t end = v + 1;
    while (end < d.size() && d[end] == d[v]) ++end;
    if (d[v] != 0) counts[d[v]] += static_cast<std::int64_t>(end - v);
    v = end;
  }
  const double voxel_ml = labels.voxel_volume() / 1000.0;
  std::vector<LabelStat> stats;
  stats.reserve(counts.size());
  for (const auto& [label, voxels] : counts) stats.push_back({label, voxels, static_cast<double>(voxels) * voxel_ml});
  return stats;
}

Mask extract_label(const LabelMap& labels, std::int32_t label) { return extract_labels(labels, {label}); }

Mask extract_labels(const LabelMap& labels, const std::vector<std::int32_t>& wanted) {
  std::vector<std::int32_t> sorted = wanted;
  std::sort(sorted.begin(), sorted.end());
  Mask mask(labels.dims, labels.voxel_to_world, 0);
  for (std::size_t v = 0; v < labels.data.size(); ++v) {
    const std::int32_t l = labels.data[v];
    mask.data[v] = std::binary_search(sorted.begin(), sorted.end(), l) ? 1 : 0;
  }
  return mask;
}

std::int64_t count_foreground(const Mask& mask) {
  return std::count_if(mask.data.begin(), mask.data.end(), [](std::uint8_t v) { return v != 0; });
}

}  // namespace pm::geo
