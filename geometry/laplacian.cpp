#include "geometry/laplacian.h"

#include <vector>

#include "geometry/topology.h"

namespace pm::geo {

Eigen::SparseMatrix<double> uniform_laplacian(const MatX3i& F, int num_vertices) {
  const auto rings = vertex_neighbors(F, num_vertices);  // throws on bad indices
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < num_vertices; ++i) {
    const auto& ring = rings[static_cast<size_t>(i)];
    if (ring.empty()) continue;
    t.emplace_back(i, i, 1.0);
    const double w = 1.0 / static_cast<double>(ring.size());
    for (int j : ring) t.emplace_back(i, j, -w);
  }
  Eigen::SparseMatrix<double> L(num_vertices, num_vertices);
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

MatX3d uniform_laplacian_coordinates(const Mesh& mesh) {
  const auto rings = vertex_neighbors(mesh.F, static_cast<int>(mesh.V.rows()));
  MatX3d delta = MatX3d::Zero(mesh.V.rows(), 3);
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const auto& ring = rings[static_cast<size_t>(i)];
    if (ring.empty()) continue;
    Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
    for (int j : ring) mean += mesh.V.row(j);
    delta.row(i) = mesh.V.row(i) - mean / static_cast<double>(ring.size());
  }
  return delta;
}

}  // namespace pm::geo
