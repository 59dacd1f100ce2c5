#include "nn/model/template_hierarchy.h"

#include <string>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/topology.h"

namespace pm::nn {

namespace {

void validate_map(const std::vector<std::vector<int>>& map, std::size_t targets, Eigen::Index sources, const char* what,
                  std::size_t l) {
  if (map.size() != targets)
    throw InputError(std::string("template hierarchy: ") + what + " map " + std::to_string(l) + " has " +
                     std::to_string(map.size()) + " entries, expected " + std::to_string(targets));
  for (const auto& list : map)
    for (int j : list)
      if (j < 0 || j >= sources)
        throw InputError(std::string("template hierarchy: ") + what + " map " + std::to_string(l) + " index " +
                         std::to_string(j) + " outside the level");
}

template <class T>
std::vector<T> as(const std::vector<double>& v) {
  return std::vector<T>(v.begin(), v.end());
}

}  // namespace

TemplateHierarchy icosphere_template(int finest_level, int num_levels) {
  const int coarsest = finest_level - num_levels + 1;
  if (num_levels < 1 || coarsest < 0 || finest_level > geo::kMaxIcosphereLevel)
    throw InputError("icosphere_template: levels " + std::to_string(coarsest) + ".." + std::to_string(finest_level) +
                     " outside 0.." + std::to_string(geo::kMaxIcosphereLevel));
  const geo::IcosphereHierarchy ico = geo::icosphere_hierarchy(finest_level);
  TemplateHierarchy h;
  for (int level = finest_level; level >= coarsest; --level) {
    const geo::Mesh& m = ico.levels[static_cast<std::size_t>(level)];
    h.levels.push_back({m.V, geo::unique_edges(m.F)});
    if (level == coarsest) break;
    // Maps between icosphere level - 1 (coarse) and level (fine).
    const auto l = static_cast<std::size_t>(level - 1);
    h.pool.push_back(ico.pool[l]);
    std::vector<std::vector<int>> up;
    for (const auto& pr : ico.parents[l]) up.push_back(pr[0] == pr[1] ? std::vector<int>{pr[0]} : std::vector<int>{pr[0], pr[1]});
    h.unpool.push_back(std::move(up));
  }
  return h;
}

void validate(const TemplateHierarchy& h) {
  if (h.levels.empty()) throw InputError("template hierarchy: no levels");
  if (h.pool.size() + 1 != h.levels.size() || h.unpool.size() + 1 != h.levels.size())
    throw InputError("template hierarchy: needs one pooling and one unpooling map per pair of levels");
  for (std::size_t l = 0; l + 1 < h.levels.size(); ++l) {
    const Eigen::Index fine = h.levels[l].V.rows(), coarse = h.levels[l + 1].V.rows();
    validate_map(h.pool[l], static_cast<std::size_t>(coarse), fine, "pooling", l);
    validate_map(h.unpool[l], static_cast<std::size_t>(fine), coarse, "unpooling", l);
  }
  for (const auto& level : h.levels)
    if (level.edges.size() && (level.edges.minCoeff() < 0 || level.edges.maxCoeff() >= level.V.rows()))
      throw InputError("template hierarchy: an edge indexes outside its level");
}

template <class T>
TemplateStructure<T> template_structure(const TemplateHierarchy& h, const std::vector<double>& sigma_factor,
                                        GateMode gate, int copies) {
  validate(h);
  if (sigma_factor.size() != h.levels.size())
    throw InputError("template structure: one sigma factor per level expected, got " + std::to_string(sigma_factor.size()));
  TemplateStructure<T> s;
  s.copies = copies;
  for (std::size_t l = 0; l < h.levels.size(); ++l) {
    const auto& level = h.levels[l];
    const Graph mesh = mesh_edge_graph(level.edges, static_cast<int>(level.V.rows()));
    const Graph self = with_self_loops(mesh);
    const double sigma = sigma_factor[l] * mean_edge_length(level.V, mesh);
    const std::vector<double> g = rbf_gates(level.V, self, sigma, gate);
    s.mesh.push_back(repeat_graph(mesh, copies));
    s.mesh_self.push_back(repeat_graph(self, copies));
    std::vector<T> gates;
    for (int c = 0; c < copies; ++c) gates.insert(gates.end(), g.begin(), g.end());
    s.gates.push_back(std::move(gates));
  }
  for (std::size_t l = 0; l + 1 < h.levels.size(); ++l) {
    s.pool.push_back(repeat_level_map(level_map(h.pool[l], static_cast<int>(h.levels[l].V.rows())), copies));
    s.unpool.push_back(repeat_level_map(level_map(h.unpool[l], static_cast<int>(h.levels[l + 1].V.rows())), copies));
    s.pool_weight.push_back(as<T>(s.pool.back().weight));
    s.unpool_weight.push_back(as<T>(s.unpool.back().weight));
  }
  return s;
}

template TemplateStructure<float> template_structure(const TemplateHierarchy&, const std::vector<double>&, GateMode, int);
template TemplateStructure<double> template_structure(const TemplateHierarchy&, const std::vector<double>&, GateMode, int);

}  // namespace pm::nn
