#include "nn/graph/pooling.h"

namespace pm::nn {

LevelMap level_map(const std::vector<std::vector<int>>& sources_of, int num_input_vertices) {
  std::vector<int> target, source;
  for (std::size_t i = 0; i < sources_of.size(); ++i)
    for (int j : sources_of[i]) target.push_back(static_cast<int>(i)), source.push_back(j);
  LevelMap map;
  map.graph = graph_from_pairs(static_cast<int>(sources_of.size()), num_input_vertices, target, source);
  map.weight.resize(map.graph.source.size());
  for (std::size_t e = 0; e < map.weight.size(); ++e) map.weight[e] = 1.0 / map.graph.degree(map.graph.target[e]);
  return map;
}

LevelMap repeat_level_map(const LevelMap& map, int copies) {
  LevelMap out;
  out.graph = repeat_graph(map.graph, copies);
  for (int c = 0; c < copies; ++c) out.weight.insert(out.weight.end(), map.weight.begin(), map.weight.end());
  return out;
}

}  // namespace pm::nn
