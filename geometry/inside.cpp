#include "geometry/inside.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {
namespace {

void check_mesh(const MatX3d& V, const MatX3i& F, const char* what) {
  if (V.rows() == 0 || F.rows() == 0) throw InputError(std::string(what) + ": empty mesh");
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()) throw InputError(std::string(what) + ": face index out of range");
}

// Sign of orient2d(P, Q, p) in the (y, z) = (j, k) plane for the canonical edge P -> Q, with p
// perturbed to p + (eps, eps^2): when p is on the edge's line the sign comes from the edge
// direction alone, the same for both faces sharing the edge. `value` gets the unperturbed value.
int edge_sign(const Eigen::Vector2d& P, const Eigen::Vector2d& Q, double py, double pz, double& value) {
  const double dy = Q.x() - P.x(), dz = Q.y() - P.y();
  value = dy * (pz - P.y()) - dz * (py - P.x());
  if (value > 0) return 1;
  if (value < 0) return -1;
  if (dz != 0) return dz > 0 ? -1 : 1;
  return dy > 0 ? 1 : -1;  // dy == dz == 0 never gets here (degenerate faces are skipped)
}

}  // namespace

Eigen::VectorXd winding_number(const MatX3d& V, const MatX3i& F, const MatX3d& queries) {
  check_mesh(V, F, "winding_number");
  Eigen::VectorXd w(queries.rows());
  pm::parallel_for(queries.rows(), 64, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t q = begin; q < end; ++q) {
      const Eigen::Vector3d p = queries.row(q);
      double sum = 0.0;
      for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Eigen::Vector3d a = V.row(F(f, 0)).transpose() - p, b = V.row(F(f, 1)).transpose() - p,
                              c = V.row(F(f, 2)).transpose() - p;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        // tan(omega / 2) = a.(b x c) / (la lb lc + (a.b) lc + (b.c) la + (c.a) lb)
        const double num = a.dot(b.cross(c));
        const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        sum += 2.0 * std::atan2(num, den);
      }
      w(q) = sum / (4.0 * M_PI);
    }
  });
  return w;
}

Mask voxelize(const Mesh& mesh, std::array<int, 3> dims, const Eigen::Matrix4d& voxel_to_world,
              const VoxelizeOptions& options) {
  check_mesh(mesh.V, mesh.F, "voxelize");
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1) throw InputError("voxelize: dims must be >= 1");
  const int s = options.supersample;
  if (s < 1 || s > 16) throw InputError("voxelize: supersample must be in [1, 16], got " + std::to_string(s));
  const Eigen::Matrix3d A = voxel_to_world.topLeftCorner<3, 3>();
  const double det = A.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-300 || !voxel_to_world.allFinite()) throw InputError("voxelize: singular voxel_to_world affine");
  const Eigen::Matrix3d A_inv = A.inverse();
  const Eigen::Vector3d t = voxel_to_world.block<3, 1>(0, 3);

  // Mesh in voxel index space.
  MatX3d U(mesh.V.rows(), 3);
  for (Eigen::Index v = 0; v < U.rows(); ++v) U.row(v) = (A_inv * (mesh.V.row(v).transpose() - t)).transpose();

  // Fine sample grid: coordinate of fine index r along an axis is (r + 0.5) / s - 0.5.
  const int nx = dims[0] * s, ny = dims[1] * s, nz = dims[2] * s;
  auto coord = [s](int r) { return (r + 0.5) / s - 0.5; };
  auto first_at_or_above = [s](double c) { return static_cast<int>(std::ceil((c + 0.5) * s - 0.5)); };
  auto last_at_or_below = [s](double c) { return static_cast<int>(std::floor((c + 0.5) * s - 0.5)); };

  std::vector<std::vector<double>> crossings(static_cast<std::size_t>(ny) * nz);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int id[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    Eigen::Vector2d P[3];
    for (int c = 0; c < 3; ++c) P[c] = {U(id[c], 1), U(id[c], 2)};
    if (P[0] == P[1] || P[1] == P[2] || P[2] == P[0]) continue;  // zero projected area
    const double ylo = std::min({P[0].x(), P[1].x(), P[2].x()}), yhi = std::max({P[0].x(), P[1].x(), P[2].x()});
    const double zlo = std::min({P[0].y(), P[1].y(), P[2].y()}), zhi = std::max({P[0].y(), P[1].y(), P[2].y()});
    const int ry0 = std::max(0, first_at_or_above(ylo)), ry1 = std::min(ny - 1, last_at_or_below(yhi));
    const int rz0 = std::max(0, first_at_or_above(zlo)), rz1 = std::min(nz - 1, last_at_or_below(zhi));
    for (int rz = rz0; rz <= rz1; ++rz) {
      for (int ry = ry0; ry <= ry1; ++ry) {
        const double py = coord(ry), pz = coord(rz);
        // Edge k runs from corner k to corner k+1 and is opposite corner k+2.
        int signs[3];
        double values[3];
        for (int k = 0; k < 3; ++k) {
          const int a = k, b = (k + 1) % 3;
          const bool forward = id[a] < id[b];
          double value;
          const int sg = forward ? edge_sign(P[a], P[b], py, pz, value) : edge_sign(P[b], P[a], py, pz, value);
          signs[k] = forward ? sg : -sg;
          values[k] = forward ? value : -value;
        }
        if (signs[0] != signs[1] || signs[1] != signs[2]) continue;
        // Barycentric weight of corner c is the edge value opposite it.
        const double sum = values[0] + values[1] + values[2];
        const double x = sum != 0.0 ? (values[1] * U(id[0], 0) + values[2] * U(id[1], 0) + values[0] * U(id[2], 0)) / sum
                                    : (U(id[0], 0) + U(id[1], 0) + U(id[2], 0)) / 3.0;
        crossings[static_cast<std::size_t>(ry) + static_cast<std::size_t>(ny) * rz].push_back(x);
      }
    }
  }

  // Per fine row: sorted crossings, parity walk along x; counts per voxel, one z-slab per task.
  Mask mask(dims, voxel_to_world, 0);
  pm::parallel_for(dims[2], 1, [&](std::ptrdiff_t k_begin, std::ptrdiff_t k_end) {
    std::vector<int> count(static_cast<std::size_t>(dims[0]) * dims[1]);
    for (std::ptrdiff_t k = k_begin; k < k_end; ++k) {
      std::fill(count.begin(), count.end(), 0);
      for (int rz = static_cast<int>(k) * s; rz < static_cast<int>(k + 1) * s; ++rz) {
        for (int ry = 0; ry < ny; ++ry) {
          std::vector<double>& xs = crossings[static_cast<std::size_t>(ry) + static_cast<std::size_t>(ny) * rz];
          if (xs.empty()) continue;
          std::sort(xs.begin(), xs.end());
          std::size_t passed = 0;
          for (int rx = 0; rx < nx; ++rx) {
            const double x = coord(rx);
            while (passed < xs.size() && xs[passed] < x) ++passed;
            if (passed % 2 == 1) ++count[static_cast<std::size_t>(rx / s) + static_cast<std::size_t>(dims[0]) * (ry / s)];
          }
        }
      }
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i)
          mask.at(i, j, static_cast<int>(k)) = 2 * count[static_cast<std::size_t>(i) + static_cast<std::size_t>(dims[0]) * j] >= s * s * s ? 1 : 0;
    }
  });
  return mask;
}

}  // namespace pm::geo
