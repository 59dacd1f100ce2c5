// Icosphere template and its subdivision hierarchy (METHOD.md §3: template and U-Net levels).
//
// Level 0 is the regular icosahedron (12 vertices, 20 faces); level l+1 splits every triangle
// of level l into four at its edge midpoints and projects the new vertices onto the unit sphere.
// #V(l) = 10 * 4^l + 2: 12, 42, 162, 642, 2562, 10242, ...; #F(l) = 20 * 4^l.
//
//   V  #V x 3 on the unit sphere (radius 1, centre 0), F  #F x 3, CCW seen from outside.
//   The vertices of level l are the first #V(l) rows of level l+1, unchanged (a prefix), so a
//   coarse vertex keeps its index at every finer level. New vertices are numbered in the sorted
//   order of the coarse edges they split, so the output is the same on every run.
//
// Throws InputError for a level outside 0..7.
#pragma once

#include <array>
#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

inline constexpr int kMaxIcosphereLevel = 7;

// The icosphere of one level.
Mesh icosphere(int level);

// One level on its own, for callers that hand a single level around.
struct IcosphereLevel {
  Mesh mesh;
};

// Levels 0..max_level and the maps between consecutive levels. For l in 0..max_level-1
// (coarse level l, fine level l+1):
//   parents[l][v]  for every vertex v of level l+1 its two parent vertices in level l: the
//                  ends of the coarse edge it splits, or (v, v) for a vertex of level l.
//                  Unpooling (coarse -> fine) averages the two parents.
//   pool[l][c]     for every vertex c of level l the fine vertices of its one-ring at level l+1,
//                  itself included, sorted ascending (c first, since c < #V(l) <= the others).
//                  Pooling (fine -> coarse) takes the max or mean over this list.
struct IcosphereHierarchy {
  std::vector<Mesh> levels;
  std::vector<std::vector<std::array<int, 2>>> parents;
  std::vector<std::vector<std::vector<int>>> pool;
};

IcosphereHierarchy icosphere_hierarchy(int max_level);

}  // namespace pm::geo
