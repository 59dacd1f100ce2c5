#include "geometry/smoothing.h"

#include <string>
#include <vector>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

using Rings = std::vector<std::vector<int>>;

Rings one_rings(const Mesh& mesh, const char* who) {
  if (mesh.F.size() > 0 && (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows())) {
    throw InputError(std::string(who) + ": face index outside [0, #V)");
  }
  return vertex_neighbors(mesh.F, static_cast<int>(mesh.V.rows()));
}

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

// Mean of X over the one-ring of every vertex; a vertex without neighbours keeps its own row.
MatX3d ring_mean(const MatX3d& X, const Rings& rings) {
  MatX3d M(X.rows(), 3);
  pm::parallel_for(X.rows(), 1024, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t i = begin; i < end; ++i) {
      const auto& ring = rings[static_cast<size_t>(i)];
      if (ring.empty()) {
        M.row(i) = X.row(i);
        continue;
      }
      Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
      for (int j : ring) sum += X.row(j);
      M.row(i) = sum / static_cast<double>(ring.size());
    }
  });
  return M;
}

// q <- q + w (mean(q) - q)
void umbrella_step(MatX3d& q, const Rings& rings, double w) { q += w * (ring_mean(q, rings) - q); }

}  // namespace

Mesh laplacian_smooth(const Mesh& mesh, const LaplacianSmoothOptions& options) {
  require(options.lambda > 0.0 && options.lambda <= 1.0,
          "laplacian_smooth: lambda must be in (0, 1]");
  require(options.iterations >= 0, "laplacian_smooth: iterations must be >= 0");
  const Rings rings = one_rings(mesh, "laplacian_smooth");
  Mesh out = mesh;
  for (int it = 0; it < options.iterations; ++it) umbrella_step(out.V, rings, options.lambda);
  return out;
}

Mesh taubin_smooth(const Mesh& mesh, const TaubinSmoothOptions& options) {
  require(options.lambda > 0.0 && options.lambda <= 1.0, "taubin_smooth: lambda must be in (0, 1]");
  require(options.mu < -options.lambda, "taubin_smooth: mu must be < -lambda");
  require(options.iterations >= 0, "taubin_smooth: iterations must be >= 0");
  const Rings rings = one_rings(mesh, "taubin_smooth");
  Mesh out = mesh;
  for (int it = 0; it < options.iterations; ++it) {
    umbrella_step(out.V, rings, options.lambda);
    umbrella_step(out.V, rings, options.mu);
  }
  return out;
}

Mesh hc_smooth(const Mesh& mesh, const HcSmoothOptions& options) {
  require(options.alpha >= 0.0 && options.alpha <= 1.0, "hc_smooth: alpha must be in [0, 1]");
  require(options.beta >= 0.0 && options.beta <= 1.0, "hc_smooth: beta must be in [0, 1]");
  require(options.iterations >= 0, "hc_smooth: iterations must be >= 0");
  const Rings rings = one_rings(mesh, "hc_smooth");
  const MatX3d& o = mesh.V;
  Mesh out = mesh;
  MatX3d& q = out.V;
  for (int it = 0; it < options.iterations; ++it) {
    const MatX3d p = ring_mean(q, rings);
    const MatX3d b = p - (options.alpha * o + (1.0 - options.alpha) * q);
    const MatX3d b_mean = ring_mean(b, rings);
    q = p - (options.beta * b + (1.0 - options.beta) * b_mean);
  }
  return out;
}

}  // namespace pm::geo
