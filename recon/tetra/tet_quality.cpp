// SICN, SIGE, gamma: METHOD.md §5 formulas, see tet_quality.h.
#include "recon/tetra/tet_quality.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/parallel.h"

namespace pm::tetra {

namespace {

// The regular unit tet's edge matrix W (columns) and its inverse.
const Eigen::Matrix3d& w_inverse() {
  static const Eigen::Matrix3d inv = [] {
    Eigen::Matrix3d w;
    w.col(0) << 1.0, 0.0, 0.0;
    w.col(1) << 0.5, std::sqrt(3.0) / 2.0, 0.0;
    w.col(2) << 0.5, std::sqrt(3.0) / 6.0, std::sqrt(2.0 / 3.0);
    return Eigen::Matrix3d(w.inverse());
  }();
  return inv;
}

double triangle_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

// SICN from the edge matrix J = [p2-p1, p3-p1, p4-p1] (det J != 0).
double sicn_of_edges(const Eigen::Matrix3d& J) {
  const Eigen::Matrix3d S = J * w_inverse();
  return sign(S.determinant()) * 3.0 / (S.norm() * S.inverse().norm());
}

// The edge matrix [p2 - p1, p3 - p1, p4 - p1]; its determinant is 6 x the signed volume.
Eigen::Matrix3d edge_matrix(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                            const Eigen::Vector3d& p4) {
  Eigen::Matrix3d J;
  J.col(0) = p2 - p1;
  J.col(1) = p3 - p1;
  J.col(2) = p4 - p1;
  return J;
}

bool measurable(double det_j) { return det_j != 0.0 && std::isfinite(det_j); }

}  // namespace

TetQuality tet_quality(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                       const Eigen::Vector3d& p4) {
  const Eigen::Matrix3d J = edge_matrix(p1, p2, p3, p4);
  const double det_j = J.determinant();
  TetQuality q;
  if (!measurable(det_j)) return q;

  q.sicn = sicn_of_edges(J);

  const Eigen::Vector3d c1 = J.col(0), c2 = J.col(1), c3 = J.col(2);
  const double v[6] = {c1.norm(), c2.norm(), c3.norm(), (c2 - c1).norm(), (c3 - c1).norm(), (c3 - c2).norm()};
  double sum = 0.0;
  for (int k : {1, 2, 3, 4}) sum += 1.0 / (v[0] * v[5] * v[k]);
  for (int k : {0, 2, 3, 5}) sum += 1.0 / (v[1] * v[4] * v[k]);
  for (int k : {0, 1, 4, 5}) sum += 1.0 / (v[2] * v[3] * v[k]);
  q.sige = std::sqrt(2.0) * det_j / 12.0 * sum;

  const double volume = det_j / 6.0;
  const double area = triangle_area(p1, p2, p3) + triangle_area(p1, p2, p4) + triangle_area(p1, p3, p4) +
                      triangle_area(p2, p3, p4);
  const double rho = 9.0 * volume / area;
  const double a = (p2 - p1).norm(), A = (p4 - p3).norm();
  const double b = (p3 - p1).norm(), B = (p4 - p2).norm();
  const double c = (p4 - p1).norm(), C = (p3 - p2).norm();
  const double aa = a * A, bb = b * B, cc = c * C;
  const double product = (aa + bb + cc) * (aa + bb - cc) * (aa - bb + cc) * (-aa + bb + cc);
  const double R = std::sqrt(std::max(product, 0.0)) / (24.0 * volume);
  q.gamma = R == 0.0 ? 0.0 : rho / R;
  return q;
}

double tet_sicn(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                const Eigen::Vector3d& p4) {
  const Eigen::Matrix3d J = edge_matrix(p1, p2, p3, p4);
  return measurable(J.determinant()) ? sicn_of_edges(J) : 0.0;
}

std::vector<TetQuality> tet_qualities(const TetMesh& mesh) {
  std::vector<TetQuality> out(static_cast<std::size_t>(mesh.T.rows()));
  parallel_for(mesh.T.rows(), 4096, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t t = begin; t < end; ++t)
      out[t] = tet_quality(mesh.V.row(mesh.T(t, 0)).transpose(), mesh.V.row(mesh.T(t, 1)).transpose(),
                           mesh.V.row(mesh.T(t, 2)).transpose(), mesh.V.row(mesh.T(t, 3)).transpose());
  });
  return out;
}

QualityStats quality_stats(const std::vector<double>& values) {
  QualityStats s;
  if (values.empty()) return s;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.argmin = static_cast<int>(std::min_element(values.begin(), values.end()) - values.begin());
  const std::size_t worst = std::min<std::size_t>(10, sorted.size());
  s.mean_worst10 = std::accumulate(sorted.begin(), sorted.begin() + worst, 0.0) / static_cast<double>(worst);
  s.mean = std::accumulate(sorted.begin(), sorted.end(), 0.0) / static_cast<double>(sorted.size());
  for (double v : values) {
    const int bin = std::clamp(static_cast<int>(std::floor((v + 1.0) / 0.2)), 0, 9);
    ++s.histogram[bin];
  }
  return s;
}

QualityReport quality_report(const TetMesh& mesh) {
  const std::vector<TetQuality> q = tet_qualities(mesh);
  std::vector<double> sicn(q.size()), sige(q.size()), gamma(q.size());
  QualityReport r;
  r.num_tets = static_cast<int>(mesh.T.rows());
  r.num_nodes = static_cast<int>(mesh.V.rows());
  for (std::size_t t = 0; t < q.size(); ++t) {
    sicn[t] = q[t].sicn;
    sige[t] = q[t].sige;
    gamma[t] = q[t].gamma;
    if (q[t].sicn < 0.0) ++r.inverted;
  }
  r.sicn = quality_stats(sicn);
  r.sige = quality_stats(sige);
  r.gamma = quality_stats(gamma);
  return r;
}

namespace {

Json stats_json(const QualityStats& s) {
  Json j = Json::object();
  j["min"] = s.min;
  j["min_element"] = s.argmin;
  j["mean_worst10"] = s.mean_worst10;
  j["mean"] = s.mean;
  Json h = Json::array();
  for (int c : s.histogram) h.push_back(c);
  j["histogram"] = h;
  return j;
}

}  // namespace

Json to_json(const QualityReport& r) {
  Json j = Json::object();
  j["tets"] = r.num_tets;
  j["nodes"] = r.num_nodes;
  j["inverted"] = r.inverted;
  j["histogram_bins"] = "10 equal bins over [-1, 1]";
  j["sicn"] = stats_json(r.sicn);
  j["sige"] = stats_json(r.sige);
  j["gamma"] = stats_json(r.gamma);
  return j;
}

Json to_json(const TetraLog& log) {
  Json j = Json::object();
  Json surfaces = Json::array();
  for (const SurfacePrepReport& r : log.surfaces) {
    Json s = Json::object();
    s["method"] = to_string(r.method);
    s["vertices_before"] = r.vertices_before;
    s["vertices_after"] = r.vertices_after;
    s["splits"] = r.splits;
    s["collapses"] = r.collapses;
    s["flips"] = r.flips;
    s["target_edge_length_mm"] = r.target_edge_length;
    s["min_angle_before_deg"] = r.min_angle_before_deg;
    s["min_angle_after_deg"] = r.min_angle_after_deg;
    s["distance_to_input_mm"] = r.distance_to_input;
    s["distance_from_input_mm"] = r.distance_from_input;
    s["hausdorff_mm"] = r.hausdorff;
    s["mean_distance_mm"] = r.mean_distance;
    s["volume_change"] = r.volume_change;
    s["reverted"] = r.reverted;
    surfaces.push_back(s);
  }
  j["surface_prep"] = surfaces;
  Json t = Json::object();
  t["rounds"] = log.improve.rounds;
  t["flips_23"] = log.improve.flips_23;
  t["edge_removals"] = log.improve.edge_removals;
  t["nodes_moved"] = log.improve.nodes_moved;
  t["nodes_inserted"] = log.improve.nodes_inserted;
  t["sicn_min_before"] = log.improve.sicn_min_before;
  t["sicn_min_after"] = log.improve.sicn_min_after;
  j["tet_improve"] = t;
  j["seconds_prep"] = log.seconds_prep;
  j["seconds_gmsh"] = log.seconds_gmsh;
  j["seconds_improve"] = log.seconds_improve;
  return j;
}

}  // namespace pm::tetra
