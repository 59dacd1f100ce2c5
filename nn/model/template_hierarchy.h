// The spherical template's multi-level structure as plain index arrays (from the icosphere
// hierarchy, geometry/icosphere.h, or any nested mesh family).
//
//   levels[0] is the finest level (the output mesh, icosphere level 4 by default), levels[l+1]
//   the next coarser one. Each level: V #V_l x 3 positions (canonical units, unit sphere) and
//   its undirected mesh edges #E_l x 2.
//   pool[l]  : for each vertex of levels[l+1], the vertices of levels[l] averaged into it
//              (its one-ring at level l, itself included).
//   unpool[l]: for each vertex of levels[l], its parents at levels[l+1] (itself when it exists
//              there, the two endpoints of the coarse edge it subdivides otherwise).
#pragma once

#include <vector>

#include "geometry/mesh.h"
#include "nn/layers/geo_conv.h"
#include "nn/graph/pooling.h"

namespace pm::nn {

struct TemplateLevel {
  geo::MatX3d V;
  geo::MatX2i edges;
};

struct TemplateHierarchy {
  std::vector<TemplateLevel> levels;              // finest first
  std::vector<std::vector<std::vector<int>>> pool;    // levels.size() - 1 maps, fine l -> coarse l+1
  std::vector<std::vector<std::vector<int>>> unpool;  // levels.size() - 1 maps, coarse l+1 -> fine l
};

// The icosphere template (geometry/icosphere.h): levels finest_level, finest_level - 1, ...,
// finest_level - num_levels + 1 (METHOD.md §3 default: 4, 3, 2). Throws InputError when a level
// would fall outside 0..geo::kMaxIcosphereLevel.
TemplateHierarchy icosphere_template(int finest_level = 4, int num_levels = 3);

// Throws InputError when the maps do not match the levels' sizes or index outside them.
void validate(const TemplateHierarchy& h);

// Per-level graphs, gates and level maps of one template, replicated for a batch of B.
template <class T>
struct TemplateStructure {
  int copies = 0;
  std::vector<Graph> mesh;             // mesh-edge graph per level (EdgeConv)
  std::vector<Graph> mesh_self;        // with self loops (GeoConv)
  std::vector<std::vector<T>> gates;   // RBF gates on mesh_self per level
  std::vector<LevelMap> pool, unpool;  // per level pair
  std::vector<std::vector<T>> pool_weight, unpool_weight;
};

// sigma_factor[l] x mean edge length of level l is that level's sigma.
template <class T>
TemplateStructure<T> template_structure(const TemplateHierarchy& h, const std::vector<double>& sigma_factor,
                                        GateMode gate, int copies);

}  // namespace pm::nn
