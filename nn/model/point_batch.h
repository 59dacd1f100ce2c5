// A batch of organs for the network and its structure step (off the tape).
//
//   points, normals  #P x 3 in the canonical frame (METHOD.md §2), unit normals; the clouds of
//                    the batch are concatenated, cloud s = rows [cloud_offsets[s], cloud_offsets[s+1])
//   organ            B organ indices in [0, num_organs) (one-hot input feature)
// Clouds may differ in size. The structure of a batch (k-NN graph, attention cells) depends only
// on the points and is computed once per batch by prepare_batch (cache it across epochs).
//
// Attention cells: the cross-attention keys are the point features max-pooled over a regular
// grid of cells_per_axis^3 cells on [-1, 1]^3 (points outside are clamped into the border
// cells); only occupied cells become keys, ordered by (cloud, cell index), so the keys are a
// function of the point *set* (permutation invariant) and of bounded count (~200 occupied cells
// of 8^3 for a surface) rather than #P, which keeps attention cost linear in the template size.
#pragma once

#include <vector>

#include "geometry/mesh.h"
#include "nn/graph/graph.h"

namespace pm::nn {

struct Batch {
  geo::MatX3d points, normals;
  std::vector<int> cloud_offsets;  // B + 1
  std::vector<int> organ;          // B
  int size() const { return static_cast<int>(organ.size()); }
};

struct BatchStructure {
  Graph knn;                       // over all points of the batch, within clouds
  std::vector<int> cell_of_point;  // #P, index into the batch's occupied cells
  int num_cells = 0;
  std::vector<int> cell_offsets;   // B + 1: cells of cloud s
  geo::MatX3d cell_centres;        // num_cells x 3
};

// Throws InputError on inconsistent sizes, offsets or organ indices (num_organs given).
void validate(const Batch& batch, int num_organs);
BatchStructure prepare_batch(const Batch& batch, int k, int cells_per_axis);

}  // namespace pm::nn
