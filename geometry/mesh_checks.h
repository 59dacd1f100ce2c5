// Is a triangle mesh fit for tetrahedral meshing (METHOD.md §7: closed, 2-manifold, genus 0, no
// self-intersection, consistently outward)? check_mesh measures every property; fe_ready()
// combines them.
//
//   V  #V x 3 positions, F  #F x 3 indices in [0, #V) (InputError otherwise).
//
// Definitions (counts are over unique undirected edges unless said otherwise):
//   boundary edge       an edge of exactly one face
//   non-manifold edge   an edge of more than two faces
//   non-manifold vertex the faces around it do not form one edge-connected fan
//   components          face-connected (faces sharing an edge), as face_components
//   euler_characteristic V - E + F over referenced vertices only
//   genus               per component (2 - chi_c) / 2 when the component is closed and
//                       edge-manifold, else -1; the mesh genus is their sum, or -1 if any is -1
//   consistently oriented no directed edge (a -> b) appears in two faces
//   outward             signed volume > 0
//   degenerate face     a repeated index, or area <= relative_area * (mean edge length)^2
//   duplicate face      same vertex set as an earlier face (either orientation)
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

struct MeshCheckOptions {
  double degenerate_relative_area = 1e-10;  // >= 0
  // false: skip the self-intersection search (the costly part on big meshes) when only the
  // topology is wanted; the report's self_intersections stays empty and fe_ready() means nothing.
  bool find_self_intersections = true;
};

struct MeshReport {
  int num_vertices = 0;
  int num_faces = 0;
  int num_edges = 0;
  int boundary_edges = 0;
  int non_manifold_edges = 0;
  int non_manifold_vertices = 0;
  int euler_characteristic = 0;
  int components = 0;
  std::vector<int> component_genus;
  int genus = -1;
  bool consistently_oriented = false;
  double signed_volume = 0.0;
  bool outward = false;
  int degenerate_faces = 0;
  int duplicate_faces = 0;
  int unreferenced_vertices = 0;
  std::vector<std::array<int, 2>> self_intersections;

  // Closed, edge- and vertex-manifold, one component of genus 0, consistent and outward, no
  // degenerate or duplicate face, no self-intersection. Unreferenced vertices are allowed.
  bool fe_ready() const;
  // One line, e.g. "V 2562 F 5120 E 7680 | closed manifold | 1 component genus 0 | ...".
  std::string summary() const;
};

MeshReport check_mesh(const Mesh& mesh, const MeshCheckOptions& options = {});

// Indices (ascending) of the degenerate faces as defined above; shared with mesh_repair.
std::vector<int> degenerate_faces(const Mesh& mesh, double relative_area);

// Indices (ascending) of faces whose vertex set repeats an earlier face's.
std::vector<int> duplicate_faces(const MatX3i& F);

}  // namespace pm::geo
