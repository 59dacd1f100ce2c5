#include "geometry/untangle.h"

#include <algorithm>

#include "common/error.h"
#include "geometry/self_intersection.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

// Vertices of the faces in `pairs`, grown by `rings` rings of neighbours; a 0/1 flag per vertex.
std::vector<char> tangled_region(const Mesh& mesh, const std::vector<std::array<int, 2>>& pairs,
                                 const std::vector<std::vector<int>>& neighbors, int rings) {
  std::vector<char> in(static_cast<std::size_t>(mesh.V.rows()), 0);
  for (const auto& pair : pairs)
    for (int f : pair)
      for (int k = 0; k < 3; ++k) in[static_cast<std::size_t>(mesh.F(f, k))] = 1;
  for (int r = 0; r < rings; ++r) {
    std::vector<char> grown = in;
    for (std::size_t v = 0; v < in.size(); ++v)
      if (in[v])
        for (int n : neighbors[v]) grown[static_cast<std::size_t>(n)] = 1;
    in.swap(grown);
  }
  return in;
}

}  // namespace

UntangleResult untangle(const Mesh& mesh, const UntangleOptions& options) {
  if (options.max_rounds < 0 || options.rings < 0 || options.steps < 1 || !(options.lambda > 0 && options.lambda <= 1))
    throw InputError("untangle: invalid options");
  UntangleResult result;
  result.mesh = mesh;
  std::vector<std::array<int, 2>> pairs = self_intersections(mesh);
  result.pairs_before = static_cast<int>(pairs.size());
  if (pairs.empty()) return result;

  const std::vector<std::vector<int>> neighbors = vertex_neighbors(mesh.F, static_cast<int>(mesh.V.rows()));
  std::vector<char> moved(static_cast<std::size_t>(mesh.V.rows()), 0);
  MatX3d& V = result.mesh.V;
  while (!pairs.empty() && result.rounds < options.max_rounds) {
    const std::vector<char> region = tangled_region(result.mesh, pairs, neighbors, options.rings + result.rounds / 4);
    for (int step = 0; step < options.steps; ++step) {
      const MatX3d before = V;
      for (Eigen::Index v = 0; v < V.rows(); ++v) {
        const auto& ring = neighbors[static_cast<std::size_t>(v)];
        if (!region[static_cast<std::size_t>(v)] || ring.empty()) continue;
        Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
        for (int n : ring) mean += before.row(n);
        mean /= static_cast<double>(ring.size());
        V.row(v) = before.row(v) + options.lambda * (mean - before.row(v));
        moved[static_cast<std::size_t>(v)] = 1;
      }
    }
    ++result.rounds;
    pairs = self_intersections(result.mesh);
  }
  result.pairs_after = static_cast<int>(pairs.size());
  result.moved_vertices = static_cast<int>(std::count(moved.begin(), moved.end(), 1));
  result.max_displacement = (V - mesh.V).rowwise().norm().maxCoeff();
  return result;
}

}  // namespace pm::geo
