// Area-uniform random points on a triangle surface, with the barycentric weights that make them
// differentiable with respect to the vertices.
//
//   V  #V x 3 positions, F  #F x 3 vertex indices.
//   A sample s lies on face f = face(s) at
//     points.row(s) = bary(s,0) V.row(F(f,0)) + bary(s,1) V.row(F(f,1)) + bary(s,2) V.row(F(f,2)),
//   evaluated in exactly that order, with bary >= 0 and summing to 1.
//   Faces are drawn with probability area / total area (cumulative-area table, searched through
//   a guide table of equal-area bins),
//   and points uniformly inside a face by the square-root trick
//     w0 = 1 - sqrt(r1), w1 = sqrt(r1) (1 - r2), w2 = sqrt(r1) r2,   r1, r2 ~ U[0, 1).
//   Zero-area faces are never drawn. The stream of pm::Rng draws is fixed (face, then r1, r2 per
//   sample), so the same seed gives the same samples; the positions are then computed in
//   parallel, the same whatever the thread count.
// Throws InputError if n < 0, an index is out of range, or the total area is zero.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "common/rng.h"
#include "geometry/mesh.h"

namespace pm::geo {

struct SurfaceSamples {
  MatX3d points;         // #n x 3
  Eigen::VectorXi face;  // #n, the face each sample lies on
  MatX3d bary;           // #n x 3 barycentric weights (w0, w1, w2) of F(face, 0..2)
};

// The per-face area CDF, built once per V and reused for every draw.
class AreaSampler {
public:
  AreaSampler() = default;
  AreaSampler(const MatX3d& V, const MatX3i& F) { build(V, F); }
  // Copies V and F (for sample()) and builds the cumulative-area table; O(#F).
  void build(const MatX3d& V, const MatX3i& F);
  // The table alone, from double (MatX3d) or float (#V x 3 row-major) positions, areas in double
  // either way; V is not kept, so draw() works and sample() throws. The table's storage is
  // reused from the previous build (an optimisation loop rebuilds it every step).
  template <class Positions>
  void build_table(const Positions& V, const MatX3i& F);
  SurfaceSamples sample(int n, Rng& rng) const;
  // The faces and barycentric weights sample() would give for the same stream, without the
  // positions (for callers that evaluate them, e.g. on an autodiff tape). `bary` is MatX3d or a
  // float row-major matrix, rounded from the double weights; `face` and `bary` are resized, their
  // storage reused.
  template <class Bary>
  void draw(int n, Rng& rng, Eigen::VectorXi& face, Bary& bary) const;
  double total_area() const { return cdf_.empty() ? 0.0 : cdf_.back(); }

private:
  MatX3d V_;
  MatX3i F_;
  int face_at(double u) const;  // the first face with cdf_ > u (std::upper_bound's answer)
  std::vector<double> cdf_;  // cdf_[f] = area of faces 0..f
  std::vector<int> guide_;   // bins_ + 1 bins of equal area: the first face of each (O(1) lookup), then padding
  std::size_t bins_ = 0;     // 2 #F
  double inverse_total_ = 0;
  int last_face_ = -1;       // the last face of positive area (guards rounding at the top)
  bool has_positions_ = false;  // built by build(): sample() may evaluate positions
};

// One-shot: AreaSampler(V, F).sample(n, rng).
SurfaceSamples sample_surface(const MatX3d& V, const MatX3i& F, int n, Rng& rng);

// Unit normal (right-hand rule over F's corner order) of the face under each sample; #n x 3.
MatX3d sample_normals(const MatX3d& V, const MatX3i& F, const SurfaceSamples& samples);

}  // namespace pm::geo
