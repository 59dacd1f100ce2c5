// The NIfTI quaternion (qform) <-> affine conversions and the orientation code (nifti.h).
#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "common/error.h"
#include "geometry/io/nifti.h"

namespace pm::geo {

Eigen::Matrix4d quatern_to_affine(const Eigen::Vector3d& bcd, const Eigen::Vector3d& offset,
                                  const Eigen::Vector3d& pixdim, double qfac) {
  double b = bcd[0], c = bcd[1], d = bcd[2];
  double a = 1.0 - (b * b + c * c + d * d);
  if (a < 1e-7) {  // a 180-degree rotation: renormalise (b, c, d), a = 0
    const double s = 1.0 / std::sqrt(b * b + c * c + d * d);
    b *= s, c *= s, d *= s;
    a = 0.0;
  } else {
    a = std::sqrt(a);
  }
  Eigen::Matrix3d R;
  R << a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c),
       2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b),
       2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b;
  Eigen::Vector3d zoom;
  for (int k = 0; k < 3; ++k) zoom[k] = std::isfinite(pixdim[k]) && pixdim[k] > 0 ? pixdim[k] : 1.0;
  if (qfac < 0) zoom[2] = -zoom[2];
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = R * zoom.asDiagonal();
  A.block<3, 1>(0, 3) = offset;
  return A;
}

Quatern affine_to_quatern(const Eigen::Matrix4d& A) {
  Quatern q;
  q.offset = A.block<3, 1>(0, 3);
  Eigen::Matrix3d M = A.topLeftCorner<3, 3>();
  for (int k = 0; k < 3; ++k) {
    q.pixdim[k] = M.col(k).norm();
    PELVIMESH_ASSERT(q.pixdim[k] > 0);
    M.col(k) /= q.pixdim[k];
  }
  // Closest orthogonal matrix (polar factor); a negative determinant goes into qfac.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  q.qfac = R.determinant() < 0 ? -1.0 : 1.0;
  if (q.qfac < 0) R.col(2) = -R.col(2);
  // Rotation -> unit quaternion (a, b, c, d), choosing the best-conditioned branch.
  double a, b, c, d;
  const double trace = R.trace();
  if (trace > 0) {
    a = 0.5 * std::sqrt(1.0 + trace);
    b = (R(2, 1) - R(1, 2)) / (4 * a), c = (R(0, 2) - R(2, 0)) / (4 * a), d = (R(1, 0) - R(0, 1)) / (4 * a);
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    b = 0.5 * std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2));
    a = (R(2, 1) - R(1, 2)) / (4 * b), c = (R(0, 1) + R(1, 0)) / (4 * b), d = (R(0, 2) + R(2, 0)) / (4 * b);
  } else if (R(1, 1) >= R(2, 2)) {
    c = 0.5 * std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2));
    a = (R(0, 2) - R(2, 0)) / (4 * c), b = (R(0, 1) + R(1, 0)) / (4 * c), d = (R(1, 2) + R(2, 1)) / (4 * c);
  } else {
    d = 0.5 * std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1));
    a = (R(1, 0) - R(0, 1)) / (4 * d), b = (R(0, 2) + R(2, 0)) / (4 * d), c = (R(1, 2) + R(2, 1)) / (4 * d);
  }
  if (a < 0) b = -b, c = -c, d = -d;  // NIfTI stores b, c, d with a >= 0 implied
  q.bcd = Eigen::Vector3d(b, c, d);
  return q;
}

std::string orientation_code(const Eigen::Matrix4d& A) {
  Eigen::Matrix3d M = A.topLeftCorner<3, 3>();
  for (int k = 0; k < 3; ++k)
    if (M.col(k).norm() > 0) M.col(k).normalize();
  const char positive[3] = {'R', 'A', 'S'}, negative[3] = {'L', 'P', 'I'};
  std::string code = "???";
  bool row_used[3] = {false, false, false}, col_used[3] = {false, false, false};
  for (int pick = 0; pick < 3; ++pick) {
    int best_row = -1, best_col = -1;
    for (int c = 0; c < 3; ++c)
      for (int row = 0; row < 3; ++row)
        if (!row_used[row] && !col_used[c] &&
            (best_row < 0 || std::abs(M(row, c)) > std::abs(M(best_row, best_col))))
          best_row = row, best_col = c;
    row_used[best_row] = col_used[best_col] = true;
    code[best_col] = M(best_row, best_col) >= 0 ? positive[best_row] : negative[best_row];
  }
  return code;
}

}  // namespace pm::geo
