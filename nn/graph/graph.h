// Graphs as plain index arrays (the structure step, off the tape): directed edges source -> target
// in CSR order by target, so the neighbours of node i are source[offset[i] .. offset[i+1]).
//
// One node set or two: `num_sources` rows feed `num_nodes` targets (equal for a k-NN or mesh
// graph; different for a pooling map from a fine to a coarse level). A batch of graphs is their
// block-diagonal union (batch_graphs), nodes of sample s offset by the sizes of samples < s.
// Within a target, sources are sorted ascending, so every aggregation is deterministic.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace pm::nn {

struct Graph {
  int num_nodes = 0;         // targets
  int num_sources = 0;       // rows the sources index
  std::vector<int> offset;   // num_nodes + 1, offset[0] = 0
  std::vector<int> source;   // #E
  std::vector<int> target;   // #E, target[e] = i for offset[i] <= e < offset[i+1]

  int num_edges() const { return static_cast<int>(source.size()); }
  int degree(int i) const { return offset[static_cast<std::size_t>(i) + 1] - offset[static_cast<std::size_t>(i)]; }
};

// From (target, source) pairs in any order; duplicates are kept. Throws InputError on an index
// outside [0, num_nodes) / [0, num_sources) or arrays of different lengths.
Graph graph_from_pairs(int num_nodes, int num_sources, std::span<const int> target, std::span<const int> source);

// The template's mesh-edge graph: every undirected edge (a, b) of `edges` (#E x 2, e.g.
// geo::unique_edges(F)) gives a -> b and b -> a. No self loops.
Graph mesh_edge_graph(const geo::MatX2i& edges, int num_vertices);

// The graph plus one self loop i -> i per node (num_nodes == num_sources required).
Graph with_self_loops(const Graph& g);

// Block-diagonal union of the samples' graphs (node and source indices offset per sample).
Graph batch_graphs(const std::vector<Graph>& graphs);

// The same graph repeated `copies` times block-diagonally (a batch of one template).
Graph repeat_graph(const Graph& g, int copies);

// k-NN graph of a batch of point clouds: P #P x 3, cloud s is rows [cloud_offsets[s],
// cloud_offsets[s+1]). Each point's sources are its min(k, size - 1) nearest other points of its
// own cloud (geo::KdTree; ties broken by the lower index), so clouds of different sizes work. Throws
// InputError when k < 1 or the offsets are not a non-decreasing cover of the rows.
Graph knn_graph(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& P,
                std::span<const int> cloud_offsets, int k);

}  // namespace pm::nn
