#include "nn/graph/graph.h"

#include <algorithm>
#include <numeric>
#include <string>

#include "common/error.h"
#include "geometry/kdtree.h"

namespace pm::nn {

namespace {

// Sorts edges by (target, source) with a counting sort on the target, then per-target sorts.
Graph build_csr(int num_nodes, int num_sources, std::vector<int> target, std::vector<int> source) {
  Graph g;
  g.num_nodes = num_nodes;
  g.num_sources = num_sources;
  g.offset.assign(static_cast<std::size_t>(num_nodes) + 1, 0);
  for (int t : target) ++g.offset[static_cast<std::size_t>(t) + 1];
  for (int i = 0; i < num_nodes; ++i) g.offset[i + 1] += g.offset[i];
  g.source.resize(source.size());
  g.target.resize(target.size());
  std::vector<int> cursor(g.offset.begin(), g.offset.end() - 1);
  for (std::size_t e = 0; e < target.size(); ++e) {
    const int slot = cursor[static_cast<std::size_t>(target[e])]++;
    g.source[slot] = source[e];
    g.target[slot] = target[e];
  }
  for (int i = 0; i < num_nodes; ++i) std::sort(g.source.begin() + g.offset[i], g.source.begin() + g.offset[i + 1]);
  return g;
}

}  // namespace

Graph graph_from_pairs(int num_nodes, int num_sources, std::span<const int> target, std::span<const int> source) {
  if (target.size() != source.size())
    throw InputError("graph_from_pairs: " + std::to_string(target.size()) + " targets but " +
                     std::to_string(source.size()) + " sources");
  if (num_nodes < 0 || num_sources < 0) throw InputError("graph_from_pairs: negative node count");
  for (std::size_t e = 0; e < target.size(); ++e)
    if (target[e] < 0 || target[e] >= num_nodes || source[e] < 0 || source[e] >= num_sources)
      throw InputError("graph_from_pairs: edge " + std::to_string(e) + " (" + std::to_string(source[e]) + " -> " +
                       std::to_string(target[e]) + ") outside the node ranges");
  return build_csr(num_nodes, num_sources, {target.begin(), target.end()}, {source.begin(), source.end()});
}

Graph mesh_edge_graph(const geo::MatX2i& edges, int num_vertices) {
  std::vector<int> target, source;
  target.reserve(2 * static_cast<std::size_t>(edges.rows()));
  source.reserve(target.capacity());
  for (Eigen::Index e = 0; e < edges.rows(); ++e) {
    const int a = edges(e, 0), b = edges(e, 1);
    if (a == b) throw InputError("mesh_edge_graph: edge " + std::to_string(e) + " is a loop");
    target.push_back(a), source.push_back(b);
    target.push_back(b), source.push_back(a);
  }
  return graph_from_pairs(num_vertices, num_vertices, target, source);
}

Graph with_self_loops(const Graph& g) {
  PELVIMESH_ASSERT(g.num_nodes == g.num_sources);
  std::vector<int> target = g.target, source = g.source;
  for (int i = 0; i < g.num_nodes; ++i) target.push_back(i), source.push_back(i);
  return build_csr(g.num_nodes, g.num_sources, std::move(target), std::move(source));
}

Graph batch_graphs(const std::vector<Graph>& graphs) {
  Graph out;
  out.offset.push_back(0);
  for (const Graph& g : graphs) {
    const int edge_base = out.num_edges();
    for (int i = 0; i < g.num_nodes; ++i) out.offset.push_back(edge_base + g.offset[static_cast<std::size_t>(i) + 1]);
    for (int e = 0; e < g.num_edges(); ++e) {
      out.source.push_back(g.source[e] + out.num_sources);
      out.target.push_back(g.target[e] + out.num_nodes);
    }
    out.num_nodes += g.num_nodes;
    out.num_sources += g.num_sources;
  }
  return out;
}

Graph repeat_graph(const Graph& g, int copies) { return batch_graphs(std::vector<Graph>(static_cast<std::size_t>(copies), g)); }

Graph knn_graph(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& P, std::span<const int> cloud_offsets,
                int k) {
  if (k < 1) throw InputError("knn_graph: k must be >= 1, got " + std::to_string(k));
  if (cloud_offsets.empty() || cloud_offsets.front() != 0 || cloud_offsets.back() != P.rows())
    throw InputError("knn_graph: cloud offsets must run from 0 to the number of points (" + std::to_string(P.rows()) + ")");
  for (std::size_t s = 0; s + 1 < cloud_offsets.size(); ++s)
    if (cloud_offsets[s + 1] < cloud_offsets[s]) throw InputError("knn_graph: cloud offsets decrease");
  std::vector<int> target, source;
  for (std::size_t s = 0; s + 1 < cloud_offsets.size(); ++s) {
    const int begin = cloud_offsets[s], end = cloud_offsets[s + 1];
    const int kk = std::min(k, end - begin - 1);
    if (kk <= 0) continue;
    // k + 1 nearest of the cloud's own tree: the point itself is among them (distance 0) unless
    // duplicates tie with it, so drop the query's own index and keep the first kk others.
    const geo::MatX3d cloud = P.middleRows(begin, end - begin);
    const geo::KdTree tree(cloud);
    const auto knn = tree.knn_all(cloud, kk + 1);
    for (int i = 0; i < end - begin; ++i) {
      int kept = 0;
      for (int m = 0; m < kk + 1 && kept < kk; ++m)
        if (const int j = knn.index(i, m); j != i) target.push_back(begin + i), source.push_back(begin + j), ++kept;
    }
  }
  return build_csr(static_cast<int>(P.rows()), static_cast<int>(P.rows()), std::move(target), std::move(source));
}

}  // namespace pm::nn
