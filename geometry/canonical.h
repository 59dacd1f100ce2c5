// The canonical frame of ../shared/METHOD.md §2: translate by the centroid of the initial
// surface's vertices, scale isotropically by 1 / (largest distance of a vertex from it); no
// rotation (world axes are anatomical axes, shared by all patients).
#pragma once

#include "geometry/mesh.h"

namespace pm::geo {

struct CanonicalFrame {
  Eigen::RowVector3d center = Eigen::RowVector3d::Zero();
  double scale = 1.0;  // canonical units per mm

  // From the vertices of an initial surface; throws InputError for fewer than 2 distinct points.
  static CanonicalFrame of(const MatX3d& V);

  MatX3d to_canonical(const MatX3d& V) const { return (V.rowwise() - center) * scale; }
  MatX3d to_world(const MatX3d& C) const { return (C / scale).rowwise() + center; }
};

}  // namespace pm::geo
