#include "geometry/sampling.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {

void AreaSampler::build(const MatX3d& V, const MatX3i& F) {
  build_table(V, F);
  V_ = V;
  F_ = F;
  has_positions_ = true;
}

template <class Positions>
void AreaSampler::build_table(const Positions& V, const MatX3i& F) {
  has_positions_ = false;
  last_face_ = -1;
  if (V.cols() != 3) throw InputError("sample_surface: expected #V x 3 positions");
  if (F.rows() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw InputError("sample_surface: face index out of range");
  // Face areas, then their running sum in face order. Serial: at the sizes of an optimisation
  // step (5120 faces, ~30 us) a parallel loop costs more than it saves.
  cdf_.resize(static_cast<std::size_t>(F.rows()));
  double total = 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).template cast<double>().transpose(),
                          p = V.row(F(f, 1)).template cast<double>().transpose(),
                          c = V.row(F(f, 2)).template cast<double>().transpose();
    const double area = 0.5 * (p - a).cross(c - a).norm();
    if (area > 0.0) last_face_ = static_cast<int>(f);
    total += area;
    cdf_[static_cast<std::size_t>(f)] = total;
  }
  if (!(total > 0.0) || !std::isfinite(total)) {
    last_face_ = -1;
    throw InputError("sample_surface: surface has zero (or non-finite) total area");
  }
  inverse_total_ = 1.0 / total;
  // Guide table: guide_[j] = the first face whose cumulative area exceeds j / #bins of the total.
  // Two bins per face: most bins then hold no face boundary, and the lookup needs no search.
  // Face f is the answer for the bins whose edge e_j lies in [cdf_[f-1], cdf_[f]): j from
  // ceil(cdf_[f-1] / w) to ceil(cdf_[f] / w) - 1. Each face writes the first 4 of its bins
  // unconditionally (padding past the end), the next face overwrites the excess, and only longer
  // runs take a loop: no chain of dependent loads, few branches. The edges need not be exact
  // (face_at walks to the exact face), only increasing.
  bins_ = 2 * cdf_.size();
  constexpr std::size_t unrolled = 4;
  guide_.resize(bins_ + 1 + unrolled);
  const double bins_per_area = static_cast<double>(bins_) / total;
  std::size_t begin = 0;
  for (std::size_t f = 0; f < cdf_.size(); ++f) {
    const std::size_t end = std::min(bins_ + 1, static_cast<std::size_t>(std::ceil(cdf_[f] * bins_per_area)));
    const int face = static_cast<int>(f);
    for (std::size_t k = 0; k < unrolled; ++k) guide_[begin + k] = face;
    for (std::size_t j = begin + unrolled; j < end; ++j) guide_[j] = face;
    begin = std::max(begin, end);
  }
  for (std::size_t j = begin; j <= bins_; ++j) guide_[j] = static_cast<int>(cdf_.size());
}

int AreaSampler::face_at(double u) const {
  // The first face whose cumulative area exceeds u, as std::upper_bound finds it: start at the
  // guide entry of u's bin, then walk (rounding in the bin index may put it one bin off). One
  // step forward is taken without a branch: the walk is mostly zero or one step, and a branch
  // on it would be mispredicted about half the time.
  const double at = u * inverse_total_ * static_cast<double>(bins_);
  std::size_t f = static_cast<std::size_t>(guide_[std::min(bins_, static_cast<std::size_t>(std::max(0.0, at)))]);
  while (f > 0 && cdf_[f - 1] > u) --f;
  if (f < cdf_.size()) f += cdf_[f] <= u ? 1 : 0;
  while (f < cdf_.size() && cdf_[f] <= u) ++f;
  return f == cdf_.size() ? last_face_ : static_cast<int>(f);
}

template <class Bary>
void AreaSampler::draw(int n, Rng& rng, Eigen::VectorXi& face, Bary& bary) const {
  using Scalar = typename Bary::Scalar;
  if (n < 0) throw InputError("sample_surface: n must be >= 0, got " + std::to_string(n));
  if (last_face_ < 0) throw InputError("AreaSampler: draw() before a successful build()");
  face.resize(n);
  bary.resize(n, 3);
  const double total = cdf_.back();
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();  // stream order: face, then r1, r2
    const double r1 = std::sqrt(rng.uniform());
    const double r2 = rng.uniform();
    face(i) = face_at(u * total);  // never a zero-area face
    bary(i, 0) = static_cast<Scalar>(1.0 - r1);
    bary(i, 1) = static_cast<Scalar>(r1 * (1.0 - r2));
    bary(i, 2) = static_cast<Scalar>(r1 * r2);
  }
}

SurfaceSamples AreaSampler::sample(int n, Rng& rng) const {
  if (n < 0) throw InputError("sample_surface: n must be >= 0, got " + std::to_string(n));
  if (!has_positions_) throw InputError("AreaSampler: sample() without a successful build() with positions");
  SurfaceSamples s;
  draw(n, rng, s.face, s.bary);
  s.points.resize(n, 3);
  pm::parallel_for(n, 1024, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t i = begin; i < end; ++i) {
      const int f = s.face(i);
      const double* w = s.bary.row(i).data();
      const double *a = V_.row(F_(f, 0)).data(), *b = V_.row(F_(f, 1)).data(), *c = V_.row(F_(f, 2)).data();
      double* p = s.points.row(i).data();
      for (int d = 0; d < 3; ++d) p[d] = w[0] * a[d] + w[1] * b[d] + w[2] * c[d];
    }
  });
  return s;
}

using FloatRows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template void AreaSampler::build_table(const MatX3d&, const MatX3i&);
template void AreaSampler::build_table(const FloatRows&, const MatX3i&);
template void AreaSampler::draw(int, Rng&, Eigen::VectorXi&, MatX3d&) const;
template void AreaSampler::draw(int, Rng&, Eigen::VectorXi&, FloatRows&) const;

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
