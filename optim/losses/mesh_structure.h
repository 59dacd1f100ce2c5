// The structure step of the mesh losses (STYLE.md habit 5): everything that depends only on the
// template's connectivity, computed once off the tape and shared by every iteration, case and
// phase (pseudo-label search, training, refinement).
#pragma once

#include <vector>

#include "geometry/mesh.h"

namespace pm::optim {

struct MeshStructure {
  geo::MatX3i F;                  // #F x 3, CCW seen from outside
  int num_vertices = 0;
  std::vector<int> edge_a, edge_b;  // unique undirected edges (a < b), #E each
  std::vector<int> corner[3];       // F's columns, #F each (for gathers)
  std::vector<int> ring_vertex;     // one-ring pairs flattened: vertex i repeated |N(i)| times ...
  std::vector<int> ring_neighbor;   // ... next to each neighbour j, sorted by (i, j)
  std::vector<int> ring_offset;     // #V + 1: the neighbours of i are ring_neighbor[ring_offset[i], ring_offset[i + 1])
  std::vector<int> face_pair_a, face_pair_b;  // the two faces of every interior edge

  // Throws InputError if F is empty or indexes outside [0, num_vertices).
  static MeshStructure from_faces(const geo::MatX3i& F, int num_vertices);
};

}  // namespace pm::optim
