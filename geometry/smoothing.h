// Classic surface smoothers, the paper's Table 3 baselines (METHOD.md §6), with uniform weights
// over one-rings (vertex_neighbors). Only positions change: F is returned unchanged, and a
// vertex in no face does not move. Boundary vertices are smoothed like interior ones.
//
//   V  #V x 3 positions, F  #F x 3 indices in [0, #V) (InputError otherwise).
//   L(q)_i = (1/|N(i)|) sum_{j in N(i)} q_j - q_i  (the umbrella operator)
//
// Options are validated at the top; a bad value throws InputError naming the field.
#pragma once

#include "geometry/mesh.h"

namespace pm::geo {

struct LaplacianSmoothOptions {
  double lambda = 0.5;  // in (0, 1]
  int iterations = 10;  // >= 0
};
// q <- q + lambda L(q), `iterations` times. Shrinks closed surfaces.
Mesh laplacian_smooth(const Mesh& mesh, const LaplacianSmoothOptions& options = {});

struct TaubinSmoothOptions {
  double lambda = 0.5;  // in (0, 1]
  double mu = -0.53;    // < -lambda (Taubin 1995: the mu step undoes the shrink)
  int iterations = 10;  // >= 0; one iteration = a lambda step then a mu step
};
Mesh taubin_smooth(const Mesh& mesh, const TaubinSmoothOptions& options = {});

struct HcSmoothOptions {
  double alpha = 0.1;   // in [0, 1]: pull towards the original positions o
  double beta = 0.5;    // in [0, 1]: weight of a vertex's own correction
  int iterations = 10;  // >= 0
};
// Humphrey's Classes (Vollmer, Mencl, Mueller 1999), per iteration with q the current points:
//   p_i = mean of q over N(i)
//   b_i = p_i - (alpha o_i + (1 - alpha) q_i)
//   q_i <- p_i - (beta b_i + (1 - beta) mean of b over N(i))
Mesh hc_smooth(const Mesh& mesh, const HcSmoothOptions& options = {});

}  // namespace pm::geo
