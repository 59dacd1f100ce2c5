#include "geometry/sampling.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include "common/error.h"

namespace pm::geo {

void AreaSampler::build(const MatX3d& V, const MatX3i& F) {
  if (F.rows() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw InputError("sample_surface: face index out of range");
  V_ = V;
  F_ = F;
  cdf_.resize(static_cast<std::size_t>(F.rows()));
  double total = 0.0;
  last_face_ = -1;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (area > 0.0) last_face_ = static_cast<int>(f);
    total += area;
    cdf_[static_cast<std::size_t>(f)] = total;
  }
  if (!(total > 0.0) || !std::isfinite(total)) throw InputError("sample_surface: surface has zero (or non-finite) total area");
}

SurfaceSamples AreaSampler::sample(int n, Rng& rng) const {
  if (n < 0) throw InputError("sample_surface: n must be >= 0, got " + std::to_string(n));
  if (last_face_ < 0) throw InputError("AreaSampler: sample() before a successful build()");
  SurfaceSamples s;
  s.points.resize(n, 3);
  s.face.resize(n);
  s.bary.resize(n, 3);
  const double total = cdf_.back();
  for (int i = 0; i < n; ++i) {
    // First face whose cumulative area exceeds u: never a zero-area face.
    const double u = rng.uniform() * total;
    const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), u);
    const int f = it == cdf_.end() ? last_face_ : static_cast<int>(it - cdf_.begin());
    const double r1 = std::sqrt(rng.uniform());
    const double r2 = rng.uniform();
    const double w0 = 1.0 - r1, w1 = r1 * (1.0 - r2), w2 = r1 * r2;
    s.face(i) = f;
    double* w = s.bary.row(i).data();
    w[0] = w0, w[1] = w1, w[2] = w2;
    const double *a = V_.row(F_(f, 0)).data(), *b = V_.row(F_(f, 1)).data(), *c = V_.row(F_(f, 2)).data();
    double* p = s.points.row(i).data();
    for (int d = 0; d < 3; ++d) p[d] = w0 * a[d] + w1 * b[d] + w2 * c[d];
  }
  return s;
}

SurfaceSamples sample_surface(const MatX3d& V, const MatX3i& F, int n, Rng& rng) {
  return AreaSampler(V, F).sample(n, rng);
}

MatX3d sample_normals(const MatX3d& V, const MatX3i& F, const SurfaceSamples& samples) {
  MatX3d N(samples.face.size(), 3);
  for (Eigen::Index i = 0; i < samples.face.size(); ++i) {
    const int f = samples.face(i);
    if (f < 0 || f >= F.rows()) throw InputError("sample_normals: sample face out of range");
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    N.row(i) = (b - a).cross(c - a).normalized();
  }
  return N;
}

}  // namespace pm::geo
