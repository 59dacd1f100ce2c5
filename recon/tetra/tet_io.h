// Writing a tetrahedral model (tet_mesh.h) to the formats FE users ask for (atomic writes).
//
//   .msh  Gmsh 4.1 (default) or 2.2, through Gmsh (gmsh_session.h): one named physical volume
//         per organ.
//   .vtk  legacy VTK ASCII unstructured grid: POINTS (double), CELLS type 10 (VTK_TETRA), and a
//         CELL_DATA int field "region" (0-based organ index).
//   .inp  Abaqus: *NODE (1-based ids), *ELEMENT, TYPE=C3D4 (1-based ids, ELSET=<organ name>),
//         one element block per organ.
// The format is chosen by the extension (case-insensitive); anything else is an InputError.
// Numbers are written with 17 significant digits, so same mesh -> same bytes.
#pragma once

#include <string>

#include "recon/tetra/tet_mesh.h"

namespace pm::tetra {

enum class MshVersion { v41 = 41, v22 = 22 };

struct TetWriteOptions {
  MshVersion msh_version = MshVersion::v41;
};

void write_tet_mesh(const std::string& path, const TetMesh& mesh, const TetWriteOptions& options = {});

// The text of the legacy .vtk and Abaqus .inp files (what write_tet_mesh writes).
std::string tet_mesh_vtk(const TetMesh& mesh);
std::string tet_mesh_abaqus(const TetMesh& mesh);

}  // namespace pm::tetra
