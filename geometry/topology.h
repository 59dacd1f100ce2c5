// Connectivity of a triangle mesh: edges, vertex and face adjacency, one-rings.
// Structure only (no positions); everything here is deterministic (sorted, no hash order).
#pragma once

#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

// Unique undirected edges, each row (a, b) with a < b, rows sorted lexicographically.
// F  #F x 3. Returns #E x 2.
MatX2i unique_edges(const MatX3i& F);

// One-ring of every vertex: the sorted, unique vertex neighbours of vertex i.
// Vertices in no face get an empty list. num_vertices >= max index + 1.
std::vector<std::vector<int>> vertex_neighbors(const MatX3i& F, int num_vertices);

// Faces incident to each vertex, sorted ascending.
std::vector<std::vector<int>> vertex_faces(const MatX3i& F, int num_vertices);

// For each face and each of its edges (k: edge from F(f,k) to F(f,(k+1)%3)) the face across
// that edge, or -1 on a boundary edge; for a non-manifold edge, the first other face found.
MatX3i face_adjacency(const MatX3i& F);

// Face-connected components: faces sharing an edge (any edge, manifold or not) are connected.
// Returns #F labels in 0..k-1, numbered in order of each component's smallest face index.
std::vector<int> face_components(const MatX3i& F);

}  // namespace pm::geo
