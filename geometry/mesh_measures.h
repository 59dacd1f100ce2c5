// Basic measures of a triangle mesh: normals, areas, volume, centroid, bounding box, edges.
//
//   V  #V x 3 positions (any unit), F  #F x 3 indices, CCW seen from outside.
// Face indices must lie in [0, #V): every function throws InputError otherwise.
// Degenerate (zero-area) faces get a zero normal and contribute nothing to areas, volume,
// centroid or vertex normals; a vertex whose faces all have zero area gets a zero normal.
#pragma once

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace pm::geo {

// Unit normal per face, (b - a) x (c - a) normalised; #F x 3. Zero row for a zero-area face.
MatX3d face_normals(const Mesh& mesh);

// Area per face; #F.
Eigen::VectorXd face_areas(const Mesh& mesh);

// Area-weighted unit vertex normals (sum of the incident faces' cross products, normalised);
// #V x 3, zero row for a vertex in no face of positive area.
MatX3d vertex_normals(const Mesh& mesh);

double total_area(const Mesh& mesh);

// Signed enclosed volume by the divergence theorem, sum over faces of a . (b x c) / 6 with the
// corners taken from the bounding box's centre (translation-invariant for a closed mesh). Positive
// for a closed mesh with outward (CCW from outside) faces; meaningless for an open mesh.
double signed_volume(const Mesh& mesh);

// Area-weighted centroid of the surface (not of the solid). Throws InputError for a mesh of
// zero total area.
Eigen::Vector3d surface_centroid(const Mesh& mesh);

struct BoundingBox {
  Eigen::Vector3d min;
  Eigen::Vector3d max;
  Eigen::Vector3d extent() const { return max - min; }
};

// Box of all vertices (referenced or not). Throws InputError for a mesh with no vertex.
BoundingBox bounding_box(const Mesh& mesh);

// Length of each unique undirected edge, in the row order of unique_edges(F); #E.
Eigen::VectorXd edge_lengths(const Mesh& mesh);

// Mean over unique edges; 0 for a mesh without edges.
double mean_edge_length(const Mesh& mesh);

}  // namespace pm::geo
