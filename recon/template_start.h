// The analytic start shape of the template: the unit sphere stretched along the principal axes of
// a point set and moved to its centroid, shared by the cold fit's ellipsoid start (recon/fit.h,
// FitStart::ellipsoid) and the network's optional ellipsoid base (recon/hot_start.h).
//
//   sphere  #V x 3 unit-sphere vertices (the icosphere template)
//   points  #P x 3 samples of the organ's surface, same frame
// Returns #V x 3: centre + S v with S = R diag(sqrt(3 lambda_k)) R^T, lambda_k the eigenvalues of
// the covariance of the points and R their eigenvectors. S is symmetric (a stretch, no rotation),
// so template vertex i stays near its own direction (the correspondence training relies on).
// Exact for a sphere sampled area-uniformly (radius a: variance a^2 / 3 per axis); for other
// ellipsoids a close approximation. Degenerate directions (lambda <= 0) collapse to 0.
// Throws InputError for an empty point set.
#pragma once

#include "geometry/mesh.h"

namespace pm::recon {

geo::MatX3d ellipsoid_start(const geo::MatX3d& sphere, const geo::MatX3d& points);

}  // namespace pm::recon
