// The one place that talks to Gmsh (Debian libgmsh-dev 4.8.4, C++ API).
//
// Gmsh is a process-wide singleton and not thread-safe: it is initialised once per process (on
// first use) and every call below holds one process-wide mutex for its whole duration, working in
// a fresh model that it clears afterwards. After a failed run Gmsh is finalised and initialised
// again on next use (4.8.4 otherwise meshes nothing on the following call). Console output is off
// unless `verbose`; Gmsh's messages are captured with its logger and its error lines become the
// reason: every Gmsh error (thrown as std::string by the API) becomes
// pm::InputError("gmsh: <what>: <reason>").
#pragma once

#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "recon/tetra/tet_mesh.h"

namespace pm::tetra {

struct GmshMeshOptions {
  double element_size = 0.0;  // Mesh.MeshSizeMax when > 0
  int algorithm_3d = 1;       // Mesh.Algorithm3D: 1 Delaunay, 10 HXT
  bool optimize = true;             // Mesh.Optimize: Gmsh's default optimiser after Delaunay/HXT
  double optimize_threshold = 0.3;  // Mesh.OptimizeThreshold: tets below this gamma are optimised
  int extra_passes = 0;             // further passes of Gmsh's default optimiser, then Relocate3D
  // Mesh.MaxIterDelaunay3D: a cap on the point-insertion iterations of Delaunay refinement
  // (0: Gmsh's default, none). Gmsh 4.8.4 can loop without end on surfaces with sliver-like
  // triangles (a Laplacian-smoothed marching-cubes bladder: 495 000 iterations, 14 500 points
  // kept, 480 000 insertions rejected, still going); a converging refinement needs about one
  // iteration per point it creates (a 2562-vertex fit: 3 500).
  int max_delaunay_iterations = 0;
  bool verbose = false;
};

// Meshes the volume inside each closed surface, each alone in a fresh model (a discrete surface,
// its surface loop and volume), Delaunay/HXT 3D plus Gmsh's default optimiser (when
// options.optimize). The surfaces must already be valid (tet_mesh.h checks them). Returns one
// mesh per surface, in order: V, T (positively oriented), region all 0; not region_names. A
// surface Gmsh cannot mesh throws InputError. One after the other: Gmsh is one per process and
// not thread-safe. (Meshing them side by side in forked processes was measured: faster in
// `pelvimesh tetra`, slower in reconstruct, where the children's copy-on-write page faults cost
// more than the second core saved; docs/reconstruct.md.)
std::vector<TetMesh> gmsh_mesh_each(const std::vector<geo::Mesh>& surfaces, const GmshMeshOptions& options);

// gmsh_mesh_each's meshes as one (merge_regions: region s is surface s).
TetMesh gmsh_mesh_volumes(const std::vector<geo::Mesh>& surfaces, const GmshMeshOptions& options);

// Writes `mesh` as a Gmsh .msh file (version 41 -> 4.1, 22 -> 2.2; InputError otherwise): one
// discrete volume and one named physical volume per region. Atomic: written next to `path`, then
// renamed.
void gmsh_write_msh(const TetMesh& mesh, const std::string& path, int version, bool verbose = false);

// Gmsh's own per-element quality of `mesh` (one value per tet, in order), by writing its
// Print.PostSICN / PostSIGE / PostGamma .pos output to a temporary file and parsing it. For tests
// (the reference of tet_quality.h). `measure`: "SICN", "SIGE" or "Gamma".
std::vector<double> gmsh_reference_quality(const TetMesh& mesh, const std::string& measure);

}  // namespace pm::tetra
