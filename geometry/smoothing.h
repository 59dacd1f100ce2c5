// Classic surface smoothers, the paper's Table 3 baselines (METHOD.md §6), with uniform weights
// over one-rings (vertex_neighbors). Only positions change: F is returned unchanged, and a
// vertex in no face does not move. Boundary vertices are smoothed like interior ones.
//
//   V  #V x 3 positions, F  #F x 3 indices in [0, #V) (InputError otherwise).
//   L(q)_i = (1/|N(i)|) sum_{j in N(i)} q_j - q_i  (the umbrella operator)
//
// Options are validated at the top; a bad value throws InputError naming the field.
#pragma once

#include <vector>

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

struct WindowedSincOptions {
  int iterations = 20;     // >= 1: the degree of the Chebyshev polynomial
  double pass_band = 0.01;  // in (0, 2): k_pb, the largest frequency kept (eigenvalue of I - W)
  bool normalize = true;    // centre on the bounding box and divide by its diagonal first
};
// Taubin, Zhang and Golub's windowed-sinc low-pass filter ("Optimal surface smoothing as filter
// design", IBM RC-20404, 1996), as VTK's vtkWindowedSincPolyDataFilter computes it: with
// K = I - W (W the one-ring average), x' = sum_i c_i T_i(I - K/2) x, T_i the Chebyshev
// polynomials, c_i the Chebyshev coefficients of the ideal low pass with cut-off
// theta = acos(1 - k_pb/2) + sigma times a Hamming window (w_i = 0.54 + 0.46 cos(i pi / (N+1))),
// sigma found by Newton steps so that the filter passes k_pb with gain 1 (to 1e-3). 3D Slicer's
// default closed-surface smoothing is this filter with 20 iterations, pass band 10^(-4 x 0.5) =
// 0.01 and normalised coordinates, on flying-edges output. Without shrinkage, unlike
// Laplacian steps; the Hamming window's gain at frequency 0 is not exactly 1, so the result is
// scaled about the centre by ~1e-3 (hence the normalisation).
Mesh windowed_sinc_smooth(const Mesh& mesh, const WindowedSincOptions& options = {});
// Its coefficients c_0 .. c_N (exposed for tests).
std::vector<double> windowed_sinc_coefficients(const WindowedSincOptions& options);

}  // namespace pm::geo

namespace pm::geo {

// The classic post-processing choices of the paper's Table 3, with the defaults above, and the
// windowed-sinc filter of 3D Slicer.
enum class Smoother { none, laplacian, taubin, hc, windowed_sinc };
Mesh smooth(const Mesh& mesh, Smoother smoother);

}  // namespace pm::geo
