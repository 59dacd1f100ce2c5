// Pooling and unpooling between icosphere levels, as mean aggregations over fixed maps.
//
//   pool    (fine -> coarse): coarse vertex c takes the mean of the fine vertices in its map
//           entry (its one-ring at the fine level, itself included): #coarse x C.
//   unpool  (coarse -> fine): fine vertex f takes the mean of its parents at the coarse level
//           (itself for a vertex that exists at the coarse level, the two edge endpoints for an
//           edge midpoint): #fine x C.
// Both are a Graph from the output level's vertices to the input level's rows with weights
// 1 / degree (LevelMap), applied by neighbor_weighted_sum. The maps come from the icosphere
// hierarchy (geometry/icosphere.h) or any list of lists; a target without sources gets 0.
#pragma once

#include <vector>

#include "nn/graph/graph.h"
#include "nn/graph/graph_ops.h"

namespace pm::nn {

struct LevelMap {
  Graph graph;                  // targets: output level, sources: input level
  std::vector<double> weight;   // 1 / degree of each edge's target
};

// sources_of[i]: the input-level vertices whose mean gives output vertex i.
LevelMap level_map(const std::vector<std::vector<int>>& sources_of, int num_input_vertices);

// The same map for a batch of `copies` samples laid out one after another.
LevelMap repeat_level_map(const LevelMap& map, int copies);

template <class T>
ad::Tensor<T> apply_level_map(const ad::Tensor<T>& x, const LevelMap& map, std::span<const T> weight) {
  return neighbor_weighted_sum(x, map.graph, weight);
}

}  // namespace pm::nn
