#include "recon/template_start.h"

#include <Eigen/Eigenvalues>

#include "common/error.h"

namespace pm::recon {

geo::MatX3d ellipsoid_start(const geo::MatX3d& sphere, const geo::MatX3d& points) {
  if (points.rows() == 0) throw InputError("ellipsoid start: no points");
  const Eigen::RowVector3d centre = points.colwise().mean();
  const geo::MatX3d centred = points.rowwise() - centre;
  const Eigen::Matrix3d covariance = centred.transpose() * centred / static_cast<double>(points.rows());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  const Eigen::Vector3d semi_axes = (3.0 * eigen.eigenvalues().cwiseMax(0.0)).cwiseSqrt();
  const Eigen::Matrix3d R = eigen.eigenvectors();
  const Eigen::Matrix3d stretch = R * semi_axes.asDiagonal() * R.transpose();
  return (sphere * stretch.transpose()).rowwise() + centre;
}

}  // namespace pm::recon
