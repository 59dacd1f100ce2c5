#include "optim/losses/mesh_structure.h"

#include "common/error.h"
#include "geometry/topology.h"

namespace pm::optim {

MeshStructure MeshStructure::from_faces(const geo::MatX3i& F, int num_vertices) {
  if (F.rows() == 0) throw InputError("mesh structure: no faces");
  if (F.minCoeff() < 0 || F.maxCoeff() >= num_vertices) throw InputError("mesh structure: face index out of range");
  MeshStructure s;
  s.F = F;
  s.num_vertices = num_vertices;
  const geo::MatX2i E = geo::unique_edges(F);
  for (Eigen::Index e = 0; e < E.rows(); ++e) {
    s.edge_a.push_back(E(e, 0));
    s.edge_b.push_back(E(e, 1));
  }
  for (int k = 0; k < 3; ++k)
    for (Eigen::Index f = 0; f < F.rows(); ++f) s.corner[k].push_back(F(f, k));
  const auto rings = geo::vertex_neighbors(F, num_vertices);
  s.ring_offset.push_back(0);
  for (int i = 0; i < num_vertices; ++i) {
    for (int j : rings[static_cast<std::size_t>(i)]) {
      s.ring_vertex.push_back(i);
      s.ring_neighbor.push_back(j);
    }
    s.ring_offset.push_back(static_cast<int>(s.ring_neighbor.size()));
  }
  const geo::MatX3i adjacent = geo::face_adjacency(F);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int g = adjacent(f, k);
      if (g > f) {  // each interior edge once
        s.face_pair_a.push_back(static_cast<int>(f));
        s.face_pair_b.push_back(g);
      }
    }
  return s;
}

}  // namespace pm::optim
