// Smoothers and the uniform Laplacian they rest on.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/laplacian.h"
#include "geometry/mesh_measures.h"
#include "geometry/smoothing.h"
#include "geometry/topology.h"

using namespace pm::geo;

namespace {

// n x n grid of vertices in the plane through `origin` spanned by u, w, jittered in-plane.
Mesh plane_patch(int n, const Eigen::Vector3d& origin, const Eigen::Vector3d& u,
                 const Eigen::Vector3d& w, std::uint64_t seed) {
  pm::Rng rng(seed);
  Mesh m;
  m.V.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double a = i + rng.uniform(-0.3, 0.3), b = j + rng.uniform(-0.3, 0.3);
      m.V.row(j * n + i) = (origin + a * u + b * w).transpose();
    }
  m.F.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int v = j * n + i;
      m.F.row(f++) << v, v + 1, v + n + 1;
      m.F.row(f++) << v, v + n + 1, v + n;
    }
  return m;
}

Mesh noisy_sphere(int level, double noise, std::uint64_t seed) {
  pm::Rng rng(seed);
  Mesh m = icosphere(level);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) *= 1.0 + noise * rng.normal();
  return m;
}

// Plain loops instead of Eigen reductions over dynamic matrices: those trip a false
// -Wmaybe-uninitialized in GCC 12's AVX-512 headers under -march=native.
double max_abs(const Eigen::MatrixXd& X) {
  double m = 0.0;
  for (Eigen::Index i = 0; i < X.size(); ++i) m = std::max(m, std::abs(X.data()[i]));
  return m;
}

double radius_variance(const Mesh& m) {
  Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) c += m.V.row(v);
  c /= static_cast<double>(m.V.rows());
  std::vector<double> r;
  double mean = 0.0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    r.push_back((m.V.row(v) - c).norm());
    mean += r.back() / static_cast<double>(m.V.rows());
  }
  double var = 0.0;
  for (double x : r) var += (x - mean) * (x - mean) / static_cast<double>(r.size());
  return var;
}

}  // namespace

TEST_CASE("uniform_laplacian: L 1 = 0, L V = the Laplacian coordinates") {
  const Mesh m = noisy_sphere(3, 0.05, 1);
  const auto L = uniform_laplacian(m.F, static_cast<int>(m.V.rows()));
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(m.V.rows());
  CHECK(max_abs(L * ones) < 1e-12);
  const MatX3d LV = L * m.V;
  const MatX3d delta = uniform_laplacian_coordinates(m);
  CHECK(max_abs(LV - delta) < 1e-12);
  // Naive: v_i minus the mean of the distinct neighbours, scanned from the faces.
  const int i = 17;
  std::vector<int> nb;
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.F(f, k) == i) {
        nb.push_back(m.F(f, (k + 1) % 3));
        nb.push_back(m.F(f, (k + 2) % 3));
      }
  std::sort(nb.begin(), nb.end());
  nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
  for (int j : nb) mean += m.V.row(j);
  CHECK((delta.row(i) - (m.V.row(i) - mean / double(nb.size()))).norm() < 1e-14);
  // A clean (convex) sphere: delta = v - mean(ring) has an outward radial component.
  const Mesh s = icosphere(3);
  const MatX3d ds = uniform_laplacian_coordinates(s);
  for (Eigen::Index v = 0; v < s.V.rows(); ++v) CHECK(ds.row(v).dot(s.V.row(v)) > 0.0);
  // An unused vertex: zero row, zero delta.
  Mesh extra = s;
  extra.V.conservativeResize(s.V.rows() + 1, 3);
  extra.V.row(s.V.rows()) << 5, 5, 5;
  CHECK(uniform_laplacian_coordinates(extra).row(s.V.rows()).norm() == 0.0);
  CHECK_THROWS_AS(uniform_laplacian(s.F, 10), pm::InputError);
}

TEST_CASE("smoothing: a flat patch stays in its plane") {
  const Eigen::Vector3d u = Eigen::Vector3d(1, 2, 0.5).normalized();
  const Eigen::Vector3d w = u.cross(Eigen::Vector3d(0, 0, 1)).normalized();
  const Eigen::Vector3d n = u.cross(w);
  const Eigen::Vector3d origin(3, -1, 2);
  const Mesh m = plane_patch(12, origin, u, w, 5);
  for (const Mesh& s : {laplacian_smooth(m), taubin_smooth(m), hc_smooth(m)}) {
    CHECK(s.F == m.F);
    REQUIRE(s.V.rows() == m.V.rows());
    CHECK(max_abs((s.V.rowwise() - origin.transpose()) * n) < 1e-9);
    CHECK(max_abs(s.V - m.V) > 1e-3);  // it did move, within the plane
  }
}

TEST_CASE("smoothing: a noisy sphere gets rounder; Laplacian shrinks most") {
  const Mesh m = noisy_sphere(4, 0.03, 7);
  const double var0 = radius_variance(m), vol0 = signed_volume(m);
  const Mesh lap = laplacian_smooth(m), tau = taubin_smooth(m), hc = hc_smooth(m);
  for (const Mesh* s : {&lap, &tau, &hc}) {
    CHECK(s->F == m.F);
    CHECK(s->V.rows() == m.V.rows());
    CHECK(radius_variance(*s) < 0.25 * var0);
  }
  const double shrink_lap = vol0 - signed_volume(lap);
  const double shrink_tau = std::abs(vol0 - signed_volume(tau));
  const double shrink_hc = std::abs(vol0 - signed_volume(hc));
  CHECK(shrink_lap > 0.0);
  CHECK(shrink_lap > 2.0 * shrink_tau);
  CHECK(shrink_lap > 2.0 * shrink_hc);
}

TEST_CASE("smoothing: zero iterations is the identity; bad options throw") {
  const Mesh m = noisy_sphere(2, 0.05, 3);
  CHECK(laplacian_smooth(m, {0.5, 0}).V == m.V);
  CHECK(taubin_smooth(m, {0.5, -0.53, 0}).V == m.V);
  CHECK(hc_smooth(m, {0.1, 0.5, 0}).V == m.V);
  CHECK_THROWS_AS(laplacian_smooth(m, {0.0, 10}), pm::InputError);
  CHECK_THROWS_AS(laplacian_smooth(m, {0.5, -1}), pm::InputError);
  CHECK_THROWS_AS(taubin_smooth(m, {0.5, -0.4, 10}), pm::InputError);
  CHECK_THROWS_AS(hc_smooth(m, {1.5, 0.5, 10}), pm::InputError);
  CHECK_THROWS_AS(hc_smooth(m, {0.1, -0.5, 10}), pm::InputError);
  Mesh bad = m;
  bad.F(0, 0) = static_cast<int>(m.V.rows());
  CHECK_THROWS_AS(laplacian_smooth(bad), pm::InputError);
}

TEST_CASE("windowed sinc: the Chebyshev series in (I + W) / 2, gain 1 at the pass band, no shrinkage") {
  // Coefficients: the filter f(k) = sum_i c_i T_i(1 - k/2) passes k_pb with gain 1 (1e-3, the
  // Newton tolerance) and attenuates the high frequencies.
  const WindowedSincOptions o;
  const std::vector<double> c = windowed_sinc_coefficients(o);
  REQUIRE(c.size() == 21);
  auto gain = [&](double k) {
    double f = 0.0;
    for (std::size_t i = 0; i < c.size(); ++i) f += c[i] * std::cos(static_cast<double>(i) * std::acos(1.0 - 0.5 * k));
    return f;
  };
  CHECK(gain(o.pass_band) == doctest::Approx(1.0).epsilon(1e-3));
  CHECK(std::abs(gain(0.5)) < 0.05);
  CHECK(std::abs(gain(1.5)) < 0.05);

  // Naive reference: the same polynomial with a dense averaging matrix W, T_i by the recursion.
  const Mesh m = noisy_sphere(1, 0.1, 11);
  const int n = static_cast<int>(m.V.rows());
  const auto rings = vertex_neighbors(m.F, n);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j : rings[static_cast<std::size_t>(i)]) W(i, j) = 1.0 / static_cast<double>(rings[static_cast<std::size_t>(i)].size());
  const Eigen::MatrixXd A = 0.5 * (Eigen::MatrixXd::Identity(n, n) + W);
  const Eigen::RowVector3d lo = m.V.colwise().minCoeff(), hi = m.V.colwise().maxCoeff();
  const Eigen::RowVector3d centre = 0.5 * (lo + hi);
  const double length = (hi - lo).norm();
  const Eigen::MatrixXd X = (m.V.rowwise() - centre) / length;
  Eigen::MatrixXd t0 = X, t1 = A * X, sum = c[0] * t0 + c[1] * t1;
  for (std::size_t i = 2; i < c.size(); ++i) {
    Eigen::MatrixXd t2 = 2.0 * A * t1 - t0;
    sum += c[i] * t2;
    t0 = t1;
    t1 = t2;
  }
  const Eigen::MatrixXd expected = (sum * length).rowwise() + centre;
  const Mesh s = windowed_sinc_smooth(m);
  CHECK(s.F == m.F);
  CHECK(max_abs(s.V - expected) < 1e-12);

  // With normalised coordinates the result moves with the mesh: translation and scale commute.
  Mesh moved = m;
  moved.V = (3.0 * m.V).rowwise() + Eigen::RowVector3d(10, -4, 7);
  CHECK(max_abs(windowed_sinc_smooth(moved).V - ((3.0 * s.V).rowwise() + Eigen::RowVector3d(10, -4, 7))) < 1e-11);

  // A noisy sphere gets rounder without the Laplacian's shrinkage.
  const Mesh noisy = noisy_sphere(4, 0.03, 7);
  const Mesh ws = windowed_sinc_smooth(noisy), lap = laplacian_smooth(noisy);
  CHECK(radius_variance(ws) < 0.25 * radius_variance(noisy));
  const double vol0 = signed_volume(noisy);
  CHECK(std::abs(signed_volume(ws) - vol0) < 0.2 * (vol0 - signed_volume(lap)));
  CHECK(smooth(noisy, Smoother::windowed_sinc).V == ws.V);

  CHECK_THROWS_AS(windowed_sinc_smooth(m, {.iterations = 0}), pm::InputError);
  CHECK_THROWS_AS(windowed_sinc_smooth(m, {.pass_band = 0.0}), pm::InputError);
  CHECK_THROWS_AS(windowed_sinc_smooth(m, {.pass_band = 2.0}), pm::InputError);
}
