#include "geometry/metrics.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "geometry/inside.h"
#include "geometry/laplacian.h"
#include "geometry/mesh_measures.h"
#include "geometry/point_grid.h"
#include "geometry/sampling.h"
#include "geometry/self_intersection.h"
#include "geometry/surface_distance.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

double mean_nearest_squared(const MatX3d& from, const PointGrid<double>& to) {
  std::vector<int> index;
  std::vector<double> squared;
  to.nearest_all(from, index, squared);
  double total = 0;
  for (double s : squared) total += s;  // fixed order
  return total / static_cast<double>(squared.size());
}

double percentile(std::vector<double> values, double q) {
  PELVIMESH_ASSERT(!values.empty());
  std::sort(values.begin(), values.end());
  // Linear interpolation between closest ranks (numpy's default).
  const double pos = q * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

void require_faces(const Mesh& m, const char* what) {
  if (m.F.rows() == 0) throw InputError(std::string(what) + ": the mesh has no faces");
}

}  // namespace

double chamfer_distance(const MatX3d& P, const MatX3d& Q) {
  if (P.rows() == 0 || Q.rows() == 0) throw InputError("chamfer distance: empty point set");
  const PointGrid<double> grid_p(P), grid_q(Q);
  return mean_nearest_squared(P, grid_q) + mean_nearest_squared(Q, grid_p);
}

double chamfer_distance(const Mesh& a, const Mesh& b, int samples, Rng& rng) {
  require_faces(a, "chamfer distance");
  require_faces(b, "chamfer distance");
  const MatX3d pa = sample_surface(a.V, a.F, samples, rng).points;
  const MatX3d pb = sample_surface(b.V, b.F, samples, rng).points;
  return chamfer_distance(pa, pb);
}

SurfaceDistances surface_distances(const Mesh& a, const Mesh& b, int samples, Rng& rng) {
  require_faces(a, "surface distance");
  require_faces(b, "surface distance");
  const MatX3d pa = sample_surface(a.V, a.F, samples, rng).points;
  const MatX3d pb = sample_surface(b.V, b.F, samples, rng).points;
  const Eigen::VectorXd ab = SurfaceDistance(b.V, b.F).distances(pa);
  const Eigen::VectorXd ba = SurfaceDistance(a.V, a.F).distances(pb);
  SurfaceDistances d;
  d.mean_a_to_b = ab.mean();
  d.mean_b_to_a = ba.mean();
  d.mean_symmetric = (ab.sum() + ba.sum()) / static_cast<double>(ab.size() + ba.size());
  d.hd95 = std::max(percentile({ab.data(), ab.data() + ab.size()}, 0.95), percentile({ba.data(), ba.data() + ba.size()}, 0.95));
  d.max = std::max(ab.maxCoeff(), ba.maxCoeff());
  return d;
}

double dice(const Mask& a, const Mask& b) {
  if (a.dims != b.dims) throw InputError("dice: masks of different dimensions");
  std::size_t both = 0, na = 0, nb = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    na += x;
    nb += y;
    both += x && y;
  }
  return na + nb == 0 ? 1.0 : 2.0 * static_cast<double>(both) / static_cast<double>(na + nb);
}

double dice_on_grid(const Mesh& a, const Mesh& b, int grid) {
  require_faces(a, "dice");
  require_faces(b, "dice");
  if (grid < 2) throw InputError("dice: grid must be at least 2");
  const Eigen::RowVector3d lo = a.V.colwise().minCoeff().cwiseMin(b.V.colwise().minCoeff());
  const Eigen::RowVector3d hi = a.V.colwise().maxCoeff().cwiseMax(b.V.colwise().maxCoeff());
  const double side = (hi - lo).maxCoeff();
  const Eigen::RowVector3d center = 0.5 * (lo + hi);
  // grid voxels whose centres span the cube [center - side/2, center + side/2].
  const double h = side / grid;
  Eigen::Matrix4d affine = Eigen::Matrix4d::Identity();
  affine.topLeftCorner<3, 3>() *= h;
  affine.block<3, 1>(0, 3) = (center - Eigen::RowVector3d::Constant(side / 2 - h / 2)).transpose();
  const std::array<int, 3> dims{grid, grid, grid};
  return dice(voxelize(a, dims, affine), voxelize(b, dims, affine));
}

double dice_against_mask(const Mesh& mesh, const Mask& mask) {
  require_faces(mesh, "dice");
  return dice(voxelize(mesh, mask.dims, mask.voxel_to_world), mask);
}

double self_intersecting_face_percent(const std::vector<std::array<int, 2>>& pairs, int faces) {
  if (faces <= 0) return 0.0;
  std::vector<char> hit(static_cast<std::size_t>(faces), 0);
  for (const auto& [f, g] : pairs) {
    PELVIMESH_ASSERT(f >= 0 && g >= 0 && f < faces && g < faces);
    hit[static_cast<std::size_t>(f)] = hit[static_cast<std::size_t>(g)] = 1;
  }
  long count = 0;
  for (char h : hit) count += h;
  return 100.0 * static_cast<double>(count) / static_cast<double>(faces);
}

double self_intersecting_face_percent(const Mesh& mesh) {
  if (mesh.F.rows() == 0) return 0.0;
  return self_intersecting_face_percent(self_intersections(mesh), static_cast<int>(mesh.F.rows()));
}

double normal_consistency(const Mesh& mesh) {
  require_faces(mesh, "normal consistency");
  const MatX3d n = face_normals(mesh);
  const MatX3i adjacent = face_adjacency(mesh.F);
  double total = 0;
  long count = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (const int g = adjacent(f, k); g > f) {
        total += 1.0 - n.row(f).dot(n.row(g));
        ++count;
      }
  return count ? total / static_cast<double>(count) : 0.0;
}

double laplacian_smoothing(const MatX3d& before, const MatX3d& after, const MatX3i& F) {
  if (before.rows() != after.rows()) throw InputError("laplacian smoothing: vertex counts differ");
  const MatX3d d0 = uniform_laplacian_coordinates({before, F});
  const MatX3d d1 = uniform_laplacian_coordinates({after, F});
  return before.rows() ? (d1 - d0).rowwise().squaredNorm().mean() : 0.0;
}

double edge_length_consistency(const Mesh& mesh) {
  require_faces(mesh, "edge length consistency");
  // Each undirected edge appears twice among directed edges, so the mean is the same.
  const MatX2i E = unique_edges(mesh.F);
  double total = 0;
  for (Eigen::Index e = 0; e < E.rows(); ++e) total += (mesh.V.row(E(e, 0)) - mesh.V.row(E(e, 1))).squaredNorm();
  return total / static_cast<double>(E.rows());
}

double volume_error(const Mesh& a, const Mesh& reference) {
  const double ref = std::abs(signed_volume(reference));
  if (!(ref > 0)) throw InputError("volume error: the reference encloses no volume");
  return std::abs(std::abs(signed_volume(a)) - ref) / ref;
}

TriangleQuality triangle_quality(const Mesh& mesh) {
  require_faces(mesh, "triangle quality");
  TriangleQuality q;
  q.min_angle_deg = 180;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    double smallest = 180;
    for (int k = 0; k < 3; ++k) {
      const Eigen::RowVector3d p = mesh.V.row(mesh.F(f, k));
      const Eigen::RowVector3d u = mesh.V.row(mesh.F(f, (k + 1) % 3)) - p;
      const Eigen::RowVector3d v = mesh.V.row(mesh.F(f, (k + 2) % 3)) - p;
      const double angle = std::atan2(u.cross(v).norm(), u.dot(v)) * 180.0 / 3.14159265358979323846;
      smallest = std::min(smallest, angle);
    }
    q.min_angle_deg = std::min(q.min_angle_deg, smallest);
    q.mean_min_angle_deg += smallest / static_cast<double>(mesh.F.rows());
    q.below_10_deg += smallest < 10;
    q.below_20_deg += smallest < 20;
  }
  return q;
}

std::vector<NormalizedScores> normalized_scores(const std::vector<MetricRow>& rows) {
  std::vector<NormalizedScores> out(rows.size());
  if (rows.empty()) return out;
  auto lower_is_better = [&](double MetricRow::*m, double NormalizedScores::*s) {
    double best = rows[0].*m;
    for (const auto& r : rows) best = std::min(best, r.*m);
    for (std::size_t i = 0; i < rows.size(); ++i)
      out[i].*s = rows[i].*m == best ? 100.0 : (best > 0 ? 100.0 * best / (rows[i].*m) : 0.0);
  };
  lower_is_better(&MetricRow::cd, &NormalizedScores::cd);
  lower_is_better(&MetricRow::nc, &NormalizedScores::nc);
  lower_is_better(&MetricRow::elc, &NormalizedScores::elc);
  lower_is_better(&MetricRow::ls, &NormalizedScores::ls);
  double best_dsc = rows[0].dsc;
  for (const auto& r : rows) best_dsc = std::max(best_dsc, r.dsc);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out[i].dsc = best_dsc > 0 ? 100.0 * rows[i].dsc / best_dsc : 0.0;
    out[i].overall = 0.35 * out[i].cd + 0.35 * out[i].dsc + 0.1 * (out[i].nc + out[i].elc + out[i].ls);
  }
  return out;
}

}  // namespace pm::geo
