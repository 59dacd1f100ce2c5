// VTK / Abaqus text and the format dispatch: see tet_io.h.
#include "recon/tetra/tet_io.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "common/error.h"
#include "common/file_io.h"
#include "recon/tetra/gmsh_session.h"

namespace pm::tetra {

namespace {

std::string lower_extension(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

void append_number(std::string& out, double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  out += buf;
}

int region_count(const TetMesh& m) {
  int n = static_cast<int>(m.region_names.size());
  for (int r : m.region) n = std::max(n, r + 1);
  return std::max(n, 1);
}

std::string region_name(const TetMesh& m, int r) {
  return static_cast<std::size_t>(r) < m.region_names.size() ? m.region_names[r] : "organ_" + std::to_string(r + 1);
}

void check_tet_mesh(const TetMesh& m) {
  if (!m.region.empty() && m.region.size() != static_cast<std::size_t>(m.T.rows()))
    throw InputError("tet mesh: region has " + std::to_string(m.region.size()) + " entries for " +
                     std::to_string(m.T.rows()) + " tets");
  if (m.T.size() > 0 && (m.T.minCoeff() < 0 || m.T.maxCoeff() >= m.V.rows()))
    throw InputError("tet mesh: node index out of range");
}

}  // namespace

std::string tet_mesh_vtk(const TetMesh& m) {
  check_tet_mesh(m);
  std::string s = "# vtk DataFile Version 3.0\npelvimesh tetrahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n";
  s += "POINTS " + std::to_string(m.V.rows()) + " double\n";
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k) s += ' ';
      append_number(s, m.V(i, k));
    }
    s += '\n';
  }
  s += "CELLS " + std::to_string(m.T.rows()) + " " + std::to_string(5 * m.T.rows()) + "\n";
  for (Eigen::Index t = 0; t < m.T.rows(); ++t)
    s += "4 " + std::to_string(m.T(t, 0)) + " " + std::to_string(m.T(t, 1)) + " " + std::to_string(m.T(t, 2)) + " " +
         std::to_string(m.T(t, 3)) + "\n";
  s += "CELL_TYPES " + std::to_string(m.T.rows()) + "\n";
  for (Eigen::Index t = 0; t < m.T.rows(); ++t) s += "10\n";
  s += "CELL_DATA " + std::to_string(m.T.rows()) + "\nSCALARS region int 1\nLOOKUP_TABLE default\n";
  for (Eigen::Index t = 0; t < m.T.rows(); ++t) s += std::to_string(m.region.empty() ? 0 : m.region[t]) + "\n";
  return s;
}

std::string tet_mesh_abaqus(const TetMesh& m) {
  check_tet_mesh(m);
  std::string s = "*HEADING\npelvimesh tetrahedral mesh (mm)\n*NODE\n";
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    s += std::to_string(i + 1);
    for (int k = 0; k < 3; ++k) {
      s += ", ";
      append_number(s, m.V(i, k));
    }
    s += '\n';
  }
  for (int r = 0; r < region_count(m); ++r) {
    s += "*ELEMENT, TYPE=C3D4, ELSET=" + region_name(m, r) + "\n";
    for (Eigen::Index t = 0; t < m.T.rows(); ++t) {
      if ((m.region.empty() ? 0 : m.region[t]) != r) continue;
      s += std::to_string(t + 1);
      for (int k = 0; k < 4; ++k) s += ", " + std::to_string(m.T(t, k) + 1);
      s += '\n';
    }
  }
  return s;
}

void write_tet_mesh(const std::string& path, const TetMesh& mesh, const TetWriteOptions& options) {
  const std::string e = lower_extension(path);
  if (e == ".msh") {
    check_tet_mesh(mesh);
    gmsh_write_msh(mesh, path, static_cast<int>(options.msh_version));
  } else if (e == ".vtk") {
    write_file_atomic(path, tet_mesh_vtk(mesh));
  } else if (e == ".inp") {
    write_file_atomic(path, tet_mesh_abaqus(mesh));
  } else {
    throw FileError(path, "unknown tetrahedral mesh format (expected .msh, .vtk or .inp)");
  }
}

}  // namespace pm::tetra
