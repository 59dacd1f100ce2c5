#include "nn/model/point_batch.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace pm::nn {

void validate(const Batch& b, int num_organs) {
  if (b.normals.rows() != b.points.rows())
    throw InputError("batch: " + std::to_string(b.points.rows()) + " points but " + std::to_string(b.normals.rows()) + " normals");
  if (b.cloud_offsets.size() != b.organ.size() + 1 || b.organ.empty())
    throw InputError("batch: needs B >= 1 organs and B + 1 cloud offsets");
  if (b.cloud_offsets.front() != 0 || b.cloud_offsets.back() != b.points.rows())
    throw InputError("batch: cloud offsets must run from 0 to the number of points");
  for (std::size_t s = 0; s < b.organ.size(); ++s) {
    if (b.cloud_offsets[s + 1] <= b.cloud_offsets[s]) throw InputError("batch: cloud " + std::to_string(s) + " is empty");
    if (b.organ[s] < 0 || b.organ[s] >= num_organs)
      throw InputError("batch: organ index " + std::to_string(b.organ[s]) + " outside [0, " + std::to_string(num_organs) + ")");
  }
  if (!b.points.allFinite() || !b.normals.allFinite()) throw InputError("batch: non-finite point or normal");
}

BatchStructure prepare_batch(const Batch& b, int k, int cells_per_axis) {
  if (cells_per_axis < 1) throw InputError("prepare_batch: cells_per_axis must be >= 1");
  BatchStructure s;
  s.knn = knn_graph(b.points, b.cloud_offsets, k);
  const int G = cells_per_axis;
  const long cells_per_cloud = static_cast<long>(G) * G * G;
  // Global cell key (cloud, cell) per point, then compacted to occupied cells in key order.
  std::vector<long> key(static_cast<std::size_t>(b.points.rows()));
  for (int c = 0; c < b.size(); ++c)
    for (int i = b.cloud_offsets[c]; i < b.cloud_offsets[c + 1]; ++i) {
      long cell = 0;
      for (int d = 0; d < 3; ++d) {
        const int q = static_cast<int>(std::floor((b.points(i, d) + 1.0) * 0.5 * G));
        cell = cell * G + std::clamp(q, 0, G - 1);
      }
      key[i] = c * cells_per_cloud + cell;
    }
  std::vector<long> occupied = key;
  std::sort(occupied.begin(), occupied.end());
  occupied.erase(std::unique(occupied.begin(), occupied.end()), occupied.end());
  s.num_cells = static_cast<int>(occupied.size());
  s.cell_of_point.resize(key.size());
  for (std::size_t i = 0; i < key.size(); ++i)
    s.cell_of_point[i] = static_cast<int>(std::lower_bound(occupied.begin(), occupied.end(), key[i]) - occupied.begin());
  s.cell_offsets.assign(static_cast<std::size_t>(b.size()) + 1, 0);
  s.cell_centres.resize(s.num_cells, 3);
  for (int j = 0; j < s.num_cells; ++j) {
    const long cloud = occupied[j] / cells_per_cloud;
    long cell = occupied[j] % cells_per_cloud;
    ++s.cell_offsets[static_cast<std::size_t>(cloud) + 1];
    for (int d = 2; d >= 0; --d, cell /= G) s.cell_centres(j, d) = -1.0 + (2.0 * static_cast<double>(cell % G) + 1.0) / G;
  }
  for (int c = 0; c < b.size(); ++c) s.cell_offsets[c + 1] += s.cell_offsets[c];
  return s;
}

}  // namespace pm::nn
