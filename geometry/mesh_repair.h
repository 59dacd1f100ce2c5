// Repairs that turn a raw surface (marching cubes, STL soup) into a clean closed mesh. Each
// step returns the repaired mesh and a count of what it changed; repair_mesh runs them all.
//
//   V  #V x 3 positions, F  #F x 3 indices in [0, #V) (InputError otherwise).
// Every step is deterministic: vertices keep their relative order, faces keep theirs.
#pragma once

#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

struct WeldOptions {
  double tolerance = 1e-9;  // > 0, same unit as V
};
struct WeldResult {
  Mesh mesh;
  std::vector<int> old_to_new;  // #V(input) -> index in mesh.V
  int merged_vertices = 0;
};
// Vertices within `tolerance` of an earlier kept vertex are merged into it (greedy in index
// order, no chaining: a cluster is the ball around its lowest-index vertex). The kept vertex
// keeps its position. Faces are re-indexed, none removed (collapsed faces are then degenerate).
WeldResult weld_vertices(const Mesh& mesh, const WeldOptions& options = {});

struct FaceRemovalResult {
  Mesh mesh;
  int removed_faces = 0;
};
// Drops faces with a repeated index or area <= relative_area * (mean edge length)^2.
FaceRemovalResult remove_degenerate_faces(const Mesh& mesh, double relative_area = 1e-10);
// Drops every face whose vertex set repeats an earlier face's (either orientation).
FaceRemovalResult remove_duplicate_faces(const Mesh& mesh);

struct VertexRemovalResult {
  Mesh mesh;
  std::vector<int> old_to_new;  // -1 for a removed vertex
  int removed_vertices = 0;
};
VertexRemovalResult remove_unreferenced_vertices(const Mesh& mesh);

struct OrientResult {
  Mesh mesh;
  int flipped_faces = 0;
  int flipped_components = 0;  // components turned outward after being made consistent
  int conflicting_edges = 0;   // manifold edges still traversed twice the same way (non-orientable)
};
// Breadth-first over manifold edges (two faces) from the lowest face of each component, flipping
// faces to agree with their neighbour; then each component with negative signed volume is flipped
// whole. Non-manifold edges are not crossed.
OrientResult orient_outward(const Mesh& mesh);

struct ComponentResult {
  Mesh mesh;
  int removed_components = 0;
  int removed_faces = 0;
};
// Keeps the face-connected component with most faces (ties: the one with the lowest face index),
// then drops the vertices it does not reference.
ComponentResult keep_largest_component(const Mesh& mesh);

struct RepairOptions {
  double weld_tolerance = 1e-9;
  double degenerate_relative_area = 1e-10;
};
struct RepairReport {
  int merged_vertices = 0;
  int degenerate_faces = 0;
  int duplicate_faces = 0;
  int removed_components = 0;
  int unreferenced_vertices = 0;
  int flipped_faces = 0;
  int flipped_components = 0;
  int conflicting_edges = 0;
};
struct RepairResult {
  Mesh mesh;
  RepairReport report;
};
// weld -> degenerate -> duplicate -> largest component -> unreferenced -> orient outward.
RepairResult repair_mesh(const Mesh& mesh, const RepairOptions& options = {});

}  // namespace pm::geo
