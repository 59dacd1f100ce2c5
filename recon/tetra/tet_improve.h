// Improving the worst tetrahedra of a mesh after Gmsh, by our own code: topological flips and
// optimisation-based smoothing of interior nodes, both raising the lowest SICN (METHOD.md §5).
//
//   mesh.V  #V x 3 node positions (mm); mesh.T  #T x 4, positively oriented (tet_mesh.h);
//   mesh.region  #T region of each tet (flips only join tets of one region).
//
// Boundary faces (faces of exactly one tet) and the nodes on them never move and are never
// changed: smoothing moves interior nodes only, flips act on interior faces (2-3) and interior
// edges (edge removal, n = 3..7 tets around the edge, which includes 3-2), node insertion
// replaces a cavity around a tet (the tet and its face neighbours, or the tets around one of
// its edges: an edge split) by the star of a new interior node placed by ascent (for tets with
// all four nodes on the surface, which nothing else can fix), and every
// operation is accepted only when it strictly raises the lowest SICN of the tets it replaces or
// moves, with every new tet positive (det > 0). So the lowest SICN never decreases, no tet is
// inverted and the volume of every region is unchanged up to rounding. Deterministic: tets
// and nodes are visited in a fixed order (ascending quality, then index); serial.
// Input tets that are already inverted or flat are left as they are (their nodes do not move).
#pragma once

namespace pm::tetra {

struct TetMesh;  // tet_mesh.h (which includes this header for TetraOptions)

struct TetImproveOptions {
  int rounds = 6;              // flip + smooth rounds (stops early when nothing improves)
  double target_sicn = 0.6;    // tets below this are worked on
  int smoothing_steps = 12;    // ascent steps per node and round
  int max_edge_ring = 7;       // largest ring of an edge removal
  bool insert_nodes = true;    // node insertion into tets still below insert_below after flips
  double insert_below = 0.45;
};

struct TetImproveStats {
  int rounds = 0;
  int flips_23 = 0;
  int edge_removals = 0;  // including 3-2 flips
  int nodes_moved = 0;
  int nodes_inserted = 0;
  double sicn_min_before = 0.0, sicn_min_after = 0.0;
};

// Improves `mesh` in place (tet order is rebuilt: survivors first, new tets after, in creation
// order; existing node rows keep their index, inserted interior nodes are appended). Throws InputError if T holds an index outside V.
TetImproveStats improve_tets(TetMesh& mesh, const TetImproveOptions& options = {});

}  // namespace pm::tetra
