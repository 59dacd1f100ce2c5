// Tetrahedral meshing of one or several closed organ surfaces with Gmsh (METHOD.md §6).
//
//   TetMesh::V  #V x 3 node positions (world mm, same frame as the input surfaces).
//   TetMesh::T  #T x 4 node indices into V, positively oriented: det[p2-p1, p3-p1, p4-p1] > 0.
//   TetMesh::region  #T, index of the input surface whose volume holds the tet (0-based).
//   TetMesh::region_names  one name per input surface (physical volume names in outputs).
//
// tetrahedralize checks every surface first (geo::check_mesh: closed, manifold, one component,
// outward, no degenerate face, no self-intersection) and that no two surfaces intersect each other,
// and throws InputError naming the surface and the offending triangle ids (instead of Gmsh's
// "Invalid boundary mesh"). The surface triangles are kept as the boundary of each volume; each
// surface becomes its own volume and physical group. Gmsh failures are InputError (gmsh_session.h).
// Bounded work, before Gmsh: a coordinate beyond +-1e6 mm (1 km: not an organ in mm) is an
// InputError; more than max_elements tetrahedra (estimated as volume / (h^3 / (6 sqrt 2)), the
// volume of a regular tet of edge h, h the element size, else the remeshing's edge length, else
// the surface's mean edge length) or remeshed triangles (area / (sqrt 3 / 4 L^2)) is a LimitError.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/limits.h"
#include "geometry/mesh.h"
#include "recon/tetra/surface_prep.h"
#include "recon/tetra/tet_improve.h"

namespace pm::tetra {

using MatX4i = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;

struct TetMesh {
  geo::MatX3d V;
  MatX4i T;
  std::vector<int> region;
  std::vector<std::string> region_names;
};

// The meshes as one: nodes and tets concatenated in order, region r of the result = mesh r (each
// mesh's own regions are dropped); no region_names.
TetMesh merge_regions(const std::vector<TetMesh>& parts);

enum class TetAlgorithm { delaunay = 1, hxt = 10 };

struct TetraOptions {
  double element_size = 0.0;  // target edge length (mm); 0: from the surface triangles
  TetAlgorithm algorithm = TetAlgorithm::delaunay;
  // Gmsh's own optimiser (Mesh.Optimize) runs when gmsh_optimize or when improve is off: after
  // the remeshing, tet_improve alone reaches the same quality and skipping Gmsh's pass saves
  // 0.01-0.2 s on a 2562-vertex fit (docs/tetra.md).
  bool gmsh_optimize = false;
  double optimize_threshold = 0.3;  // Gmsh optimises tets whose gamma is below this (0..1)
  int extra_passes = 0;             // extra Gmsh optimiser + Relocate3D passes after meshing
  int max_delaunay_iterations = 0;  // Gmsh's Mesh.MaxIterDelaunay3D (gmsh_session.h); 0: no cap
  std::vector<std::string> names;  // one per surface; empty: "organ_1", "organ_2", ...
  bool verbose = false;             // Gmsh console output on stdout
  bool prepare_surfaces = true;     // surface_prep.h on every surface before Gmsh
  SurfacePrepOptions surface_prep;
  bool improve = true;              // tet_improve.h on the Gmsh mesh
  TetImproveOptions tet_improve;
  double max_elements = default_max_elements;  // estimated tets / remeshed triangles (LimitError beyond)
};

// What the two improvement stages did (for the quality report).
struct TetraLog {
  std::vector<SurfacePrepReport> surfaces;  // one per surface when prepare_surfaces
  TetImproveStats improve;                  // when improve
  double seconds_gmsh = 0.0, seconds_prep = 0.0, seconds_improve = 0.0;
};

// The surfaces are checked as given (check_surfaces_for_meshing: a failure is thrown before any
// change), then prepared (prepare_surfaces) and meshed.
TetMesh tetrahedralize(const std::vector<geo::Mesh>& surfaces, const TetraOptions& options = {},
                       TetraLog* log = nullptr);

// Checks done by tetrahedralize before Gmsh; throws InputError on the first failure.
void check_surfaces_for_meshing(const std::vector<geo::Mesh>& surfaces, const std::vector<std::string>& names);

// Tetrahedra Gmsh makes in a closed surface for target edge length h (mm), estimated as above.
double estimated_tets(const geo::Mesh& surface, double h);

}  // namespace pm::tetra
