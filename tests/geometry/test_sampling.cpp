#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/sampling.h"

using namespace pm;
using namespace pm::geo;

namespace {


double face_area(const MatX3d& V, const MatX3i& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  return 0.5 * (b - a).cross(c - a).norm();
}

}  // namespace

TEST_CASE("per-face sample counts follow face areas (chi-square)") {
  // Separate right triangles whose areas span four decades (2.2^f / 2), one of zero area.
  const int nf = 12;
  MatX3d V(3 * nf, 3);
  MatX3i F(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const double base = f == 6 ? 0.0 : std::pow(2.2, f);
    V.row(3 * f) << 0, 0, f;
    V.row(3 * f + 1) << base, 0, f;
    V.row(3 * f + 2) << 0, 1, f;
    F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  double total = 0;
  for (int f = 0; f < nf; ++f) total += face_area(V, F, f);
  REQUIRE(face_area(V, F, 6) == 0.0);

  Rng rng(42);
  const int n = 200000;
  const SurfaceSamples s = sample_surface(V, F, n, rng);
  std::vector<int> count(nf, 0);
  for (int i = 0; i < n; ++i) ++count[s.face(i)];
  CHECK(count[6] == 0);
  double chi2 = 0;
  int df = -1;
  for (int f = 0; f < nf; ++f) {
    const double expected = n * face_area(V, F, f) / total;
    if (expected < 5) continue;
    chi2 += (count[f] - expected) * (count[f] - expected) / expected;
    ++df;
  }
  CAPTURE(chi2);
  CHECK(df >= 8);
  CHECK(chi2 < df + 6 * std::sqrt(2.0 * df));  // ~6 sigma above the chi-square mean
}

TEST_CASE("samples are the barycentric combination, with valid weights, uniform inside a face") {
  const Mesh m = icosphere(2);
  Rng rng(1);
  const SurfaceSamples s = sample_surface(m.V, m.F, 20000, rng);
  REQUIRE(s.points.rows() == 20000);
  double worst = 0;
  int in_corner_zone = 0;
  for (Eigen::Index i = 0; i < s.points.rows(); ++i) {
    const int f = s.face(i);
    REQUIRE(f >= 0);
    REQUIRE(f < m.F.rows());
    const Eigen::RowVector3d w = s.bary.row(i);
    CHECK(w.minCoeff() >= 0.0);
    CHECK(w.maxCoeff() <= 1.0);
    CHECK(std::abs(w.sum() - 1.0) < 1e-15);
    const Eigen::RowVector3d p = w(0) * m.V.row(m.F(f, 0)) + w(1) * m.V.row(m.F(f, 1)) + w(2) * m.V.row(m.F(f, 2));
    worst = std::max(worst, (p - s.points.row(i)).norm());
    if (w(0) > 0.5) ++in_corner_zone;  // the corner sub-triangle w0 > 1/2 holds a quarter of the area
  }
  CHECK(worst < 1e-15);
  CHECK(std::abs(in_corner_zone / 20000.0 - 0.25) < 0.015);
  // Face normals of the samples: unit and outward on the sphere.
  const MatX3d N = sample_normals(m.V, m.F, s);
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    CHECK(std::abs(N.row(i).norm() - 1.0) < 1e-12);
    CHECK(N.row(i).dot(s.points.row(i)) > 0.9);
  }
}

TEST_CASE("sampling is deterministic by seed; AreaSampler matches sample_surface") {
  const Mesh m = icosphere(3);
  Rng a(9), b(9), c(10);
  const SurfaceSamples s1 = sample_surface(m.V, m.F, 1000, a);
  const SurfaceSamples s2 = sample_surface(m.V, m.F, 1000, b);
  const SurfaceSamples s3 = sample_surface(m.V, m.F, 1000, c);
  CHECK(s1.points == s2.points);
  CHECK(s1.face == s2.face);
  CHECK(s1.bary == s2.bary);
  CHECK(s1.points != s3.points);
  const AreaSampler sampler(m.V, m.F);
  Rng d(9);
  const SurfaceSamples s4 = sampler.sample(1000, d);
  CHECK(s4.points == s1.points);
  CHECK(s4.face == s1.face);
  double area = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) area += face_area(m.V, m.F, f);
  CHECK(sampler.total_area() == doctest::Approx(area).epsilon(1e-12));
  CHECK(sampler.sample(0, d).points.rows() == 0);
}

TEST_CASE("draw() gives sample()'s faces and weights; the table from float positions; storage reuse") {
  const Mesh m = icosphere(3);
  const AreaSampler full(m.V, m.F);
  Rng a(5), b(5), c(5);
  const SurfaceSamples s = full.sample(2000, a);
  Eigen::VectorXi face;
  MatX3d bary;
  full.draw(2000, b, face, bary);
  CHECK(face == s.face);
  CHECK(bary == s.bary);
  // Float positions (as the objective keeps them): the areas are computed in double from the
  // float values, so the table is the one of the positions cast to double.
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Vf = m.V.cast<float>();
  AreaSampler table;
  const Mesh other = icosphere(2);  // a smaller table first: the rebuild must resize, not keep it
  table.build_table(MatX3d(other.V * 2.0), other.F);
  table.build_table(Vf, m.F);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bary_f;
  table.draw(2000, c, face, bary_f);
  Rng d(5);
  const SurfaceSamples reference = AreaSampler(Vf.cast<double>(), m.F).sample(2000, d);
  CHECK(face == reference.face);
  CHECK(bary_f == reference.bary.cast<float>());
  CHECK(table.total_area() == doctest::Approx(full.total_area()).epsilon(1e-6));
  Rng e(0);
  CHECK_THROWS_AS(table.sample(1, e), InputError);  // no positions kept
  MatX3d flat(3, 3);
  flat << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  MatX3i one(1, 3);
  one << 0, 1, 2;
  CHECK_THROWS_AS(table.build_table(flat, one), InputError);
  CHECK_THROWS_AS(table.draw(1, e, face, bary), InputError);  // a failed build leaves no table
}

TEST_CASE("the face search equals a naive cumulative scan on the same draws (zero-area faces too)") {
  // Faces of very different areas, with degenerate ones among them, first and last included.
  Mesh m = icosphere(3);
  Rng shape(4);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) *= 1.0 + 0.8 * shape.uniform();
  m.F.row(0) << m.F(0, 0), m.F(0, 0), m.F(0, 1);
  m.F.row(17) << m.F(17, 1), m.F(17, 1), m.F(17, 1);
  m.F.row(m.F.rows() - 1) << m.F(3, 0), m.F(3, 0), m.F(3, 2);
  Rng rng(21), replay(21);
  const SurfaceSamples s = sample_surface(m.V, m.F, 4000, rng);
  std::vector<double> cdf;
  double total = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) cdf.push_back(total += face_area(m.V, m.F, f));
  for (int i = 0; i < 4000; ++i) {
    const double u = replay.uniform() * total;
    Eigen::Index f = 0;
    while (f < m.F.rows() && cdf[static_cast<std::size_t>(f)] <= u) ++f;  // first cdf > u
    const double r1 = std::sqrt(replay.uniform()), r2 = replay.uniform();
    REQUIRE(s.face(i) == f);
    CHECK(face_area(m.V, m.F, f) > 0);
    CHECK(s.bary(i, 0) == 1.0 - r1);
    CHECK(s.bary(i, 2) == r1 * r2);
  }
}

TEST_CASE("sampling rejects zero area, bad indices and negative counts") {
  Rng rng(0);
  MatX3d V(3, 3);
  V << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  MatX3i F(1, 3);
  F << 0, 1, 2;
  CHECK_THROWS_AS(sample_surface(V, F, 10, rng), InputError);
  CHECK_THROWS_AS(sample_surface(V, MatX3i(0, 3), 10, rng), InputError);
  V.row(2) << 0, 1, 0;
  CHECK_NOTHROW(sample_surface(V, F, 10, rng));
  CHECK_THROWS_AS(sample_surface(V, F, -1, rng), InputError);
  CHECK_THROWS_AS(AreaSampler().sample(1, rng), InputError);
  F(0, 2) = 3;
  CHECK_THROWS_AS(sample_surface(V, F, 10, rng), InputError);
}

TEST_CASE("timing: 5000 samples on the 5120-face icosphere") {
  const Mesh m = icosphere(4);
  REQUIRE(m.F.rows() == 5120);
  Rng rng(3);
  const int reps = 200;
  // Minimum over repetitions: the least disturbed by other processes on a shared machine.
  Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
  double build_and_sample = 1e30, sample_only = 1e30;
  const AreaSampler sampler(m.V, m.F);
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    mean += sample_surface(m.V, m.F, 5000, rng).points.colwise().mean();
    const auto t1 = std::chrono::steady_clock::now();
    mean += sampler.sample(5000, rng).points.colwise().mean();
    const auto t2 = std::chrono::steady_clock::now();
    build_and_sample = std::min(build_and_sample, std::chrono::duration<double, std::milli>(t1 - t0).count());
    sample_only = std::min(sample_only, std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  MESSAGE("sample_surface (build CDF + 5000 samples, 5120 faces): " << build_and_sample
          << " ms; AreaSampler::sample(5000): " << sample_only << " ms (min of " << reps << ")");
  CHECK((mean / (2.0 * reps)).norm() < 0.01);  // samples centred on the sphere's centre
}
