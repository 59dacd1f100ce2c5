// The triangle-surface type every geometry function speaks (libigl-style plain matrices).
//
//   V  #V x 3 vertex positions, row-major (one point per contiguous row). Units are those of the
//      caller: world mm (RAS+) for anything read from or written to disk, canonical units inside
//      the fit.
//   F  #F x 3 vertex indices into V, counter-clockwise seen from outside (outward normals by the
//      right-hand rule).
#pragma once

#include <Eigen/Core>

namespace pm::geo {

using MatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX2i = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

struct Mesh {
  MatX3d V;
  MatX3i F;

  Eigen::Index num_vertices() const { return V.rows(); }
  Eigen::Index num_faces() const { return F.rows(); }
};

}  // namespace pm::geo
