// Uniform (umbrella) Laplacian of a triangle mesh, used by the LS metric (METHOD.md §5) and the
// smoothers. Structure only: weights 1/deg over the one-ring, no cotangents.
//
//   V  #V x 3 positions, F  #F x 3 indices in [0, #V) (InputError otherwise).
//   delta_i = v_i - (1/|N(i)|) sum_{j in N(i)} v_j, N(i) = vertex_neighbors(F)[i].
//   A vertex in no face has an empty one-ring: delta_i = 0 and an all-zero row of L.
#pragma once

#include <Eigen/Sparse>

#include "geometry/mesh.h"

namespace pm::geo {

// L  #V x #V, L_ii = 1 and L_ij = -1/|N(i)| for j in N(i) (row-normalised, not symmetric).
// L * 1 = 0 and L * V = uniform_laplacian_coordinates(mesh).
Eigen::SparseMatrix<double> uniform_laplacian(const MatX3i& F, int num_vertices);

// delta  #V x 3, the uniform Laplacian coordinate of every vertex.
MatX3d uniform_laplacian_coordinates(const Mesh& mesh);

}  // namespace pm::geo
