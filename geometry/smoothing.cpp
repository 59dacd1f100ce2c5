#include "geometry/smoothing.h"

#include <cmath>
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

std::vector<double> windowed_sinc_coefficients(const WindowedSincOptions& o) {
  require(o.iterations >= 1, "windowed_sinc_smooth: iterations must be >= 1");
  require(o.pass_band > 0.0 && o.pass_band < 2.0, "windowed_sinc_smooth: pass band must be in (0, 2)");
  const int n = o.iterations;
  const double pi = 3.141592653589793;
  const double theta = std::acos(1.0 - 0.5 * o.pass_band);
  std::vector<double> w(n + 1), c(n + 1), dc(n + 1);
  for (int i = 0; i <= n; ++i) w[i] = 0.54 + 0.46 * std::cos(i * pi / (n + 1));
  // Newton on sigma so that f(k_pb) = 1; as in VTK, the step uses the derivative of the
  // Chebyshev series in x (dc), not in sigma.
  double sigma = 0.0;
  for (int step = 0; step < 500; ++step) {
    c[0] = w[0] * (theta + sigma) / pi;
    for (int i = 1; i <= n; ++i) c[i] = 2.0 * w[i] * std::sin(i * (theta + sigma)) / (i * pi);
    if (n == 1) break;  // a first-order filter has no free offset
    dc[n] = dc[n - 1] = 0.0;
    if (n > 1) dc[n - 2] = 2.0 * (n - 1) * c[n - 1];
    for (int i = n - 3; i >= 0; --i) dc[i] = dc[i + 2] + 2.0 * (i + 1) * c[i + 1];
    double f = 0.0, df = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double t = std::cos(i * theta);  // T_i(1 - k_pb / 2)
      f += c[i] * t;
      df += dc[i] * t;
    }
    if (std::abs(f - 1.0) < 1e-3) break;
    sigma -= (f - 1.0) / df;
  }
  return c;
}

Mesh windowed_sinc_smooth(const Mesh& mesh, const WindowedSincOptions& options) {
  const std::vector<double> c = windowed_sinc_coefficients(options);
  const Rings rings = one_rings(mesh, "windowed_sinc_smooth");
  Mesh out = mesh;
  if (mesh.V.rows() == 0) return out;
  Eigen::RowVector3d centre = Eigen::RowVector3d::Zero();
  double length = 1.0;
  if (options.normalize) {
    const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff(), hi = mesh.V.colwise().maxCoeff();
    centre = 0.5 * (lo + hi);
    length = (hi - lo).norm();
    if (!(length > 0.0)) length = 1.0;
  }
  // Chebyshev recursion in A = I - K/2 = (I + W) / 2: x_{i+1} = 2 A x_i - x_{i-1}, x_1 = A x_0.
  MatX3d x0 = (mesh.V.rowwise() - centre) / length;
  auto A = [&](const MatX3d& x) { return MatX3d(0.5 * (x + ring_mean(x, rings))); };
  MatX3d x1 = A(x0);
  MatX3d sum = c[0] * x0 + c[1] * x1;
  for (std::size_t i = 2; i < c.size(); ++i) {
    MatX3d x2 = 2.0 * A(x1) - x0;
    sum += c[i] * x2;
    x0 = std::move(x1);
    x1 = std::move(x2);
  }
  out.V = (sum * length).rowwise() + centre;
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)  // vertices in no face stay
    if (rings[static_cast<std::size_t>(v)].empty()) out.V.row(v) = mesh.V.row(v);
  return out;
}

}  // namespace pm::geo

namespace pm::geo {

Mesh smooth(const Mesh& mesh, Smoother smoother) {
  switch (smoother) {
    case Smoother::laplacian: return laplacian_smooth(mesh);
    case Smoother::taubin: return taubin_smooth(mesh);
    case Smoother::hc: return hc_smooth(mesh);
    case Smoother::windowed_sinc: return windowed_sinc_smooth(mesh);
    case Smoother::none: break;
  }
  return mesh;
}

}  // namespace pm::geo
