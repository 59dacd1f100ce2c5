#include "geometry/mesh_measures.h"

#include <Eigen/Geometry>
#include <string>

#include "common/error.h"
#include "geometry/topology.h"

namespace pm::geo {

namespace {

void check_faces(const Mesh& mesh, const char* who) {
  if (mesh.F.size() == 0) return;
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows()) {
    throw InputError(std::string(who) + ": face index outside [0, #V)");
  }
}

Eigen::Vector3d corner(const Mesh& mesh, Eigen::Index f, int k) {
  return mesh.V.row(mesh.F(f, k)).transpose();
}

// (b - a) x (c - a): twice the area times the unit normal.
Eigen::Vector3d doubled_area_normal(const Mesh& mesh, Eigen::Index f) {
  const Eigen::Vector3d a = corner(mesh, f, 0);
  return (corner(mesh, f, 1) - a).cross(corner(mesh, f, 2) - a);
}

}  // namespace

MatX3d face_normals(const Mesh& mesh) {
  check_faces(mesh, "face_normals");
  MatX3d N(mesh.F.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d n = doubled_area_normal(mesh, f);
    const double len = n.norm();
    N.row(f) = len > 0.0 ? Eigen::RowVector3d(n.transpose() / len) : Eigen::RowVector3d::Zero();
  }
  return N;
}

Eigen::VectorXd face_areas(const Mesh& mesh) {
  check_faces(mesh, "face_areas");
  Eigen::VectorXd A(mesh.F.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) A(f) = 0.5 * doubled_area_normal(mesh, f).norm();
  return A;
}

MatX3d vertex_normals(const Mesh& mesh) {
  check_faces(mesh, "vertex_normals");
  MatX3d N = MatX3d::Zero(mesh.V.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3d n = doubled_area_normal(mesh, f).transpose();
    for (int k = 0; k < 3; ++k) N.row(mesh.F(f, k)) += n;
  }
  for (Eigen::Index v = 0; v < N.rows(); ++v) {
    const double len = N.row(v).norm();
    if (len > 0.0) N.row(v) /= len;
  }
  return N;
}

// Plain loops for the sums: Eigen's vectorised sum() trips a false -Wmaybe-uninitialized in
// GCC 12's AVX-512 headers under -march=native.
double total_area(const Mesh& mesh) {
  const Eigen::VectorXd area = face_areas(mesh);
  double sum = 0.0;
  for (Eigen::Index f = 0; f < area.size(); ++f) sum += area(f);
  return sum;
}

double signed_volume(const Mesh& mesh) {
  check_faces(mesh, "signed_volume");
  // The tetrahedra reach to the bounding box's centre instead of the origin: the same sum for a
  // closed mesh, without the cancellation that products of coordinates far from the origin have
  // (a 3 mm sphere 1e7 mm away came out at -7.6e5 mm^3).
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  if (mesh.V.rows() > 0) {
    const BoundingBox box = bounding_box(mesh);
    o = 0.5 * (box.min + box.max);
  }
  double six_volume = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = corner(mesh, f, 0) - o, b = corner(mesh, f, 1) - o, c = corner(mesh, f, 2) - o;
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

Eigen::Vector3d surface_centroid(const Mesh& mesh) {
  check_faces(mesh, "surface_centroid");
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const double a = 0.5 * doubled_area_normal(mesh, f).norm();
    weighted += a * (corner(mesh, f, 0) + corner(mesh, f, 1) + corner(mesh, f, 2)) / 3.0;
    area += a;
  }
  if (!(area > 0.0)) throw InputError("surface_centroid: mesh has zero surface area");
  return weighted / area;
}

BoundingBox bounding_box(const Mesh& mesh) {
  if (mesh.V.rows() == 0) throw InputError("bounding_box: mesh has no vertices");
  return {mesh.V.colwise().minCoeff().transpose(), mesh.V.colwise().maxCoeff().transpose()};
}

Eigen::VectorXd edge_lengths(const Mesh& mesh) {
  check_faces(mesh, "edge_lengths");
  const MatX2i E = unique_edges(mesh.F);
  Eigen::VectorXd len(E.rows());
  for (Eigen::Index e = 0; e < E.rows(); ++e)
    len(e) = (mesh.V.row(E(e, 0)) - mesh.V.row(E(e, 1))).norm();
  return len;
}

double mean_edge_length(const Mesh& mesh) {
  const Eigen::VectorXd len = edge_lengths(mesh);
  double sum = 0.0;
  for (Eigen::Index e = 0; e < len.size(); ++e) sum += len(e);
  return len.size() > 0 ? sum / static_cast<double>(len.size()) : 0.0;
}

}  // namespace pm::geo
