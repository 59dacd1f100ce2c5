#include "geometry/sampling.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {

void AreaSampler::build(const MatX3d& V, const MatX3i& F) {
  if (F.rows() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw InputError("sample_surface: face index out of range");
  V_ = V;
  F_ = F;
  cdf_.resize(static_cast<std::size_t>(F.rows()));
  // Face areas in parallel, then their running sum in face order (the same bits either way).
  pm::parallel_for(F.rows(), 2048, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t f = b; f < e; ++f) {
      const Eigen::Vector3d a = V.row(F(f, 0)), p = V.row(F(f, 1)), c = V.row(F(f, 2));
      cdf_[static_cast<std::size_t>(f)] = 0.5 * (p - a).cross(c - a).norm();
    }
  });
  double total = 0.0;
  last_face_ = -1;
  for (std::size_t f = 0; f < cdf_.size(); ++f) {
    if (cdf_[f] > 0.0) last_face_ = static_cast<int>(f);
    total += cdf_[f];
    cdf_[f] = total;
  }
  if (!(total > 0.0) || !std::isfinite(total)) throw InputError("sample_surface: surface has zero (or non-finite) total area");
  // Guide table: guide_[j] = the first face whose cumulative area exceeds j / #guide of the total.
  const std::size_t bins = cdf_.size();
  guide_.resize(bins + 1);
  std::size_t f = 0;
  for (std::size_t j = 0; j <= bins; ++j) {
    const double edge = total * static_cast<double>(j) / static_cast<double>(bins);
    while (f < cdf_.size() && cdf_[f] <= edge) ++f;
    guide_[j] = static_cast<int>(f);
  }
}

int AreaSampler::face_at(double u) const {
  // The first face whose cumulative area exceeds u, as std::upper_bound finds it: start at the
  // guide entry of u's bin, then walk (rounding in the bin index may put it one bin off).
  const std::size_t bins = guide_.size() - 1;
  const double at = u / cdf_.back() * static_cast<double>(bins);
  std::size_t f = static_cast<std::size_t>(guide_[std::min(bins, static_cast<std::size_t>(std::max(0.0, at)))]);
  while (f > 0 && cdf_[f - 1] > u) --f;
  while (f < cdf_.size() && cdf_[f] <= u) ++f;
  return f == cdf_.size() ? last_face_ : static_cast<int>(f);
}

SurfaceSamples AreaSampler::sample(int n, Rng& rng) const {
  if (n < 0) throw InputError("sample_surface: n must be >= 0, got " + std::to_string(n));
  if (last_face_ < 0) throw InputError("AreaSampler: sample() before a successful build()");
  SurfaceSamples s;
  s.points.resize(n, 3);
  s.face.resize(n);
  s.bary.resize(n, 3);
  // The draws in stream order (face, then r1, r2 per sample), then the samples in parallel.
  std::vector<double> draws(3 * static_cast<std::size_t>(n));
  for (double& d : draws) d = rng.uniform();
  const double total = cdf_.back();
  pm::parallel_for(n, 1024, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t i = begin; i < end; ++i) {
      const double* r = draws.data() + 3 * i;
      const int f = face_at(r[0] * total);  // never a zero-area face
      const double r1 = std::sqrt(r[1]);
      const double r2 = r[2];
      const double w0 = 1.0 - r1, w1 = r1 * (1.0 - r2), w2 = r1 * r2;
      s.face(i) = f;
      double* w = s.bary.row(i).data();
      w[0] = w0, w[1] = w1, w[2] = w2;
      const double *a = V_.row(F_(f, 0)).data(), *b = V_.row(F_(f, 1)).data(), *c = V_.row(F_(f, 2)).data();
      double* p = s.points.row(i).data();
      for (int d = 0; d < 3; ++d) p[d] = w0 * a[d] + w1 * b[d] + w2 * c[d];
    }
  });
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
