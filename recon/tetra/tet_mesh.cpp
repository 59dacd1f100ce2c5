// Checks before Gmsh, then Gmsh: see tet_mesh.h.
#include "recon/tetra/tet_mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "geometry/self_intersection.h"
#include "recon/tetra/gmsh_session.h"

namespace pm::tetra {

namespace {

constexpr std::size_t kListedPairs = 8;

std::string list_pairs(const std::vector<std::array<int, 2>>& pairs, const char* sep) {
  std::ostringstream s;
  for (std::size_t i = 0; i < std::min(pairs.size(), kListedPairs); ++i)
    s << (i ? ", " : "") << pairs[i][0] << sep << pairs[i][1];
  if (pairs.size() > kListedPairs) s << ", ... (" << pairs.size() << " pairs)";
  return s.str();
}

std::string surface_name(const std::vector<std::string>& names, std::size_t s) {
  return s < names.size() ? names[s] : "surface " + std::to_string(s + 1);
}

// Pairs (f of surface a, g of surface b) that intersect, a < b: the self-intersections of the
// concatenated mesh that straddle the two (no shared vertices, so plain triangle tests).
std::vector<std::array<int, 2>> cross_intersections(const geo::Mesh& a, const geo::Mesh& b) {
  const Eigen::Vector3d lo_a = a.V.colwise().minCoeff(), hi_a = a.V.colwise().maxCoeff();
  const Eigen::Vector3d lo_b = b.V.colwise().minCoeff(), hi_b = b.V.colwise().maxCoeff();
  if ((lo_a.array() > hi_b.array()).any() || (lo_b.array() > hi_a.array()).any()) return {};
  geo::Mesh both;
  both.V.resize(a.V.rows() + b.V.rows(), 3);
  both.V << a.V, b.V;
  both.F.resize(a.F.rows() + b.F.rows(), 3);
  both.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  std::vector<std::array<int, 2>> out;
  const int fa = static_cast<int>(a.F.rows());
  for (const auto& p : geo::self_intersections(both))
    if (p[0] < fa && p[1] >= fa) out.push_back({p[0], p[1] - fa});
  return out;
}

// No two surfaces intersect each other (InputError otherwise).
void check_no_cross_intersections(const std::vector<geo::Mesh>& surfaces, const std::vector<std::string>& names) {
  for (std::size_t a = 0; a < surfaces.size(); ++a)
    for (std::size_t b = a + 1; b < surfaces.size(); ++b) {
      const auto pairs = cross_intersections(surfaces[a], surfaces[b]);
      if (!pairs.empty())
        throw InputError(surface_name(names, a) + " and " + surface_name(names, b) +
                         " intersect, triangles (" + surface_name(names, a) + " x " + surface_name(names, b) +
                         ") " + list_pairs(pairs, " x "));
    }
}

// The element counts the options ask for, before any remeshing or Gmsh (LimitError beyond).
void check_work(const std::vector<geo::Mesh>& surfaces, const TetraOptions& options) {
  const double remesh_length = options.prepare_surfaces && options.surface_prep.method == SurfacePrepMethod::remesh
                                   ? options.surface_prep.remesh.target_edge_length
                                   : 0.0;
  double tets = 0.0, triangles = 0.0, volume_ml = 0.0;
  for (const auto& s : surfaces) {
    const double h = options.element_size > 0 ? options.element_size
                     : remesh_length > 0      ? remesh_length
                                              : geo::mean_edge_length(s);
    tets += estimated_tets(s, h);
    volume_ml += std::abs(geo::signed_volume(s)) / 1000.0;
    if (remesh_length > 0) triangles += geo::total_area(s) / (std::sqrt(3.0) / 4.0 * remesh_length * remesh_length);
  }
  char what[128];
  std::snprintf(what, sizeof what, "tetrahedralize: remeshing to %.3g mm edges would make", remesh_length);
  check_limit(triangles, options.max_elements, limit_elements, what, "triangles");
  const double h = options.element_size > 0 ? options.element_size : remesh_length;
  if (h > 0)
    std::snprintf(what, sizeof what, "tetrahedralize: %.3g mm elements in %.4g mL would make about", h, volume_ml);
  else
    std::snprintf(what, sizeof what, "tetrahedralize: elements of the surface's edge length in %.4g mL would make about",
                  volume_ml);
  check_limit(tets, options.max_elements, limit_elements, what, "tetrahedra");
}

// One report for the organs improved separately: counts added, the lowest SICN before and after,
// the most rounds any organ took.
TetImproveStats combine(const std::vector<TetImproveStats>& parts) {
  TetImproveStats out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const TetImproveStats& p = parts[i];
    out.rounds = std::max(out.rounds, p.rounds);
    out.flips_23 += p.flips_23;
    out.edge_removals += p.edge_removals;
    out.nodes_moved += p.nodes_moved;
    out.nodes_inserted += p.nodes_inserted;
    out.sicn_min_before = i == 0 ? p.sicn_min_before : std::min(out.sicn_min_before, p.sicn_min_before);
    out.sicn_min_after = i == 0 ? p.sicn_min_after : std::min(out.sicn_min_after, p.sicn_min_after);
  }
  return out;
}

}  // namespace

double estimated_tets(const geo::Mesh& surface, double h) {
  return std::abs(geo::signed_volume(surface)) / (h * h * h / (6.0 * std::sqrt(2.0)));
}

void check_surfaces_for_meshing(const std::vector<geo::Mesh>& surfaces, const std::vector<std::string>& names) {
  if (surfaces.empty()) throw InputError("tetrahedralize: no surface given");
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    const std::string who = surface_name(names, s);
    if (surfaces[s].F.rows() < 4) throw InputError(who + ": fewer than 4 triangles, not a closed surface");
    geo::check_coordinates_mm(surfaces[s], who);
    const geo::MeshReport r = geo::check_mesh(surfaces[s]);
    if (!r.self_intersections.empty())
      throw InputError(who + ": self-intersecting surface, triangles " + list_pairs(r.self_intersections, " x "));
    if (r.boundary_edges > 0)
      throw InputError(who + ": not closed (" + std::to_string(r.boundary_edges) + " boundary edges)");
    if (r.non_manifold_edges > 0 || r.non_manifold_vertices > 0)
      throw InputError(who + ": not manifold (" + std::to_string(r.non_manifold_edges) + " edges, " +
                       std::to_string(r.non_manifold_vertices) + " vertices)");
    if (r.degenerate_faces > 0 || r.duplicate_faces > 0) {
      const auto bad = geo::degenerate_faces(surfaces[s], geo::MeshCheckOptions{}.degenerate_relative_area);
      std::ostringstream ids;
      for (std::size_t i = 0; i < std::min<std::size_t>(bad.size(), kListedPairs); ++i) ids << (i ? ", " : "") << bad[i];
      throw InputError(who + ": " + std::to_string(r.degenerate_faces) + " degenerate and " +
                       std::to_string(r.duplicate_faces) + " duplicate triangles" +
                       (bad.empty() ? std::string() : " (degenerate: " + ids.str() + ")"));
    }
    if (r.components != 1) throw InputError(who + ": " + std::to_string(r.components) + " components, expected 1");
    if (!r.consistently_oriented) throw InputError(who + ": triangles not consistently oriented");
    if (!r.outward) throw InputError(who + ": normals point inward (negative volume)");
  }
  check_no_cross_intersections(surfaces, names);
}

TetMesh merge_regions(const std::vector<TetMesh>& parts) {
  Eigen::Index nodes = 0, tets = 0;
  for (const TetMesh& p : parts) nodes += p.V.rows(), tets += p.T.rows();
  TetMesh out;
  out.V.resize(nodes, 3);
  out.T.resize(tets, 4);
  out.region.reserve(static_cast<std::size_t>(tets));
  Eigen::Index v0 = 0, t0 = 0;
  for (std::size_t r = 0; r < parts.size(); ++r) {
    const TetMesh& p = parts[r];
    out.V.middleRows(v0, p.V.rows()) = p.V;
    out.T.middleRows(t0, p.T.rows()) = p.T.array() + static_cast<int>(v0);
    out.region.insert(out.region.end(), static_cast<std::size_t>(p.T.rows()), static_cast<int>(r));
    v0 += p.V.rows(), t0 += p.T.rows();
  }
  return out;
}

TetMesh tetrahedralize(const std::vector<geo::Mesh>& input, const TetraOptions& options, TetraLog* log) {
  if (!options.names.empty() && options.names.size() != input.size())
    throw InputError("tetrahedralize: " + std::to_string(options.names.size()) + " names for " +
                     std::to_string(input.size()) + " surfaces");
  TetraLog local_log;
  TetraLog& out_log = log ? *log : local_log;
  out_log = TetraLog{};
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  std::vector<geo::Mesh> surfaces = input;
  auto t0 = Clock::now();
  check_surfaces_for_meshing(surfaces, options.names);  // refuse bad input before touching it
  check_work(surfaces, options);
  if (options.prepare_surfaces) {
    out_log.surfaces.resize(surfaces.size());
    pm::parallel_for(static_cast<std::ptrdiff_t>(surfaces.size()), 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
      for (std::ptrdiff_t s = begin; s < end; ++s)
        surfaces[s] = prepare_surface(input[s], options.surface_prep, &out_log.surfaces[s]);
    });
    try {
      // Each prepared surface is the input or FE-ready (prepare_surface): only the pairs are left.
      check_no_cross_intersections(surfaces, options.names);
    } catch (const InputError&) {
      // Each prepared surface is valid (prepare_surface reverts otherwise), but two surfaces
      // close together may touch after the relaxation: mesh the inputs as given.
      surfaces = input;
      for (auto& r : out_log.surfaces) r = SurfacePrepReport{}, r.reverted = true;
    }
  }
  out_log.seconds_prep = since(t0);
  GmshMeshOptions g;
  g.element_size = options.element_size;
  g.algorithm_3d = static_cast<int>(options.algorithm);
  g.verbose = options.verbose;
  g.optimize = options.gmsh_optimize || !options.improve;
  g.optimize_threshold = options.optimize_threshold;
  g.extra_passes = options.extra_passes;
  g.max_delaunay_iterations = options.max_delaunay_iterations;
  t0 = Clock::now();
  std::vector<TetMesh> parts = gmsh_mesh_each(surfaces, g);
  out_log.seconds_gmsh = since(t0);
  if (options.improve) {
    // Organ by organ (they share no node), side by side.
    t0 = Clock::now();
    std::vector<TetImproveStats> stats(parts.size());
    pm::parallel_for(static_cast<std::ptrdiff_t>(parts.size()), 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
      for (std::ptrdiff_t s = begin; s < end; ++s) stats[s] = improve_tets(parts[s], options.tet_improve);
    });
    out_log.improve = combine(stats);
    out_log.seconds_improve = since(t0);
  }
  TetMesh mesh = merge_regions(parts);
  for (std::size_t s = 0; s < input.size(); ++s)
    mesh.region_names.push_back(s < options.names.size() ? options.names[s] : "organ_" + std::to_string(s + 1));
  return mesh;
}

}  // namespace pm::tetra
