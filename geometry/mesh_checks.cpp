#include "geometry/mesh_checks.h"

#include <algorithm>
#include <numeric>
#include <sstream>
#include <tuple>

#include "common/error.h"
#include "geometry/mesh_measures.h"
#include "geometry/self_intersection.h"

namespace pm::geo {

namespace {

struct EdgeUse {
  int a, b, face;  // a < b
  bool operator<(const EdgeUse& o) const {
    return std::tie(a, b, face) < std::tie(o.a, o.b, o.face);
  }
};

// Faces around vertex v linked when they share an edge (v, w): one group = one fan. `spokes` and
// `parent` are scratch buffers (reused across vertices: no allocation per vertex).
bool is_single_fan(const MatX3i& F, int v, const int* faces, std::size_t count, std::vector<std::array<int, 2>>& spokes,
                   std::vector<int>& parent) {
  if (count <= 1) return true;
  spokes.clear();  // (w, local face index)
  for (std::size_t i = 0; i < count; ++i) {
    for (int k = 0; k < 3; ++k) {
      const int w = F(faces[i], k);
      if (w != v) spokes.push_back({w, static_cast<int>(i)});
    }
  }
  std::sort(spokes.begin(), spokes.end());
  parent.resize(count);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)];
    return x;
  };
  std::size_t groups = count;
  for (std::size_t i = 1; i < spokes.size(); ++i) {
    if (spokes[i][0] != spokes[i - 1][0]) continue;
    const int ra = find(spokes[i][1]), rb = find(spokes[i - 1][1]);
    if (ra != rb) {
      parent[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
      --groups;
    }
  }
  return groups == 1;
}

// Faces connected through shared edges, from the edge uses sorted by (a, b, face): the same
// labels as topology.h's face_components (components numbered in the order of their first face).
std::vector<int> components_from_uses(const std::vector<EdgeUse>& uses, int nf) {
  std::vector<int> parent(static_cast<std::size_t>(nf));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  };
  for (std::size_t i = 1; i < uses.size(); ++i) {
    if (uses[i].a != uses[i - 1].a || uses[i].b != uses[i - 1].b) continue;
    const int ra = find(uses[i].face), rb = find(uses[i - 1].face);
    if (ra != rb) parent[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
  }
  std::vector<int> label(static_cast<std::size_t>(nf), -1);
  int count = 0;
  for (int f = 0; f < nf; ++f) {
    const int r = find(f);
    if (label[static_cast<std::size_t>(r)] < 0) label[static_cast<std::size_t>(r)] = count++;
    label[static_cast<std::size_t>(f)] = label[static_cast<std::size_t>(r)];
  }
  return label;
}

void check_relative_area(double relative_area) {
  if (!(relative_area >= 0.0)) throw InputError("degenerate_faces: relative_area must be >= 0");
}

// Faces with a repeated corner or an area at most relative_area x h^2 (h: the mean edge length).
std::vector<int> degenerate_faces_at(const Mesh& mesh, const Eigen::VectorXd& area, double relative_area, double h) {
  const double threshold = relative_area * h * h;
  std::vector<int> out;
  for (int f = 0; f < mesh.F.rows(); ++f) {
    const bool repeated = mesh.F(f, 0) == mesh.F(f, 1) || mesh.F(f, 1) == mesh.F(f, 2) ||
                          mesh.F(f, 0) == mesh.F(f, 2);
    if (repeated || area(f) <= threshold) out.push_back(f);
  }
  return out;
}

}  // namespace

std::vector<int> degenerate_faces(const Mesh& mesh, double relative_area) {
  check_relative_area(relative_area);
  const Eigen::VectorXd area = face_areas(mesh);  // validates indices
  return degenerate_faces_at(mesh, area, relative_area, mean_edge_length(mesh));
}

std::vector<int> duplicate_faces(const MatX3i& F) {
  std::vector<std::array<int, 4>> keys;  // sorted corners, face
  keys.reserve(static_cast<size_t>(F.rows()));
  for (int f = 0; f < F.rows(); ++f) {
    std::array<int, 3> c{F(f, 0), F(f, 1), F(f, 2)};
    std::sort(c.begin(), c.end());
    keys.push_back({c[0], c[1], c[2], f});
  }
  std::sort(keys.begin(), keys.end());
  std::vector<int> out;
  for (size_t i = 1; i < keys.size(); ++i) {
    if (keys[i][0] == keys[i - 1][0] && keys[i][1] == keys[i - 1][1] &&
        keys[i][2] == keys[i - 1][2]) {
      out.push_back(keys[i][3]);  // the later face of an equal run (sorted by face within it)
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

MeshReport check_mesh(const Mesh& mesh, const MeshCheckOptions& options) {
  const MatX3i& F = mesh.F;
  const int nv = static_cast<int>(mesh.V.rows()), nf = static_cast<int>(F.rows());
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= nv)) {
    throw InputError("check_mesh: face index outside [0, #V)");
  }
  MeshReport r;
  r.num_vertices = nv;
  r.num_faces = nf;

  check_relative_area(options.degenerate_relative_area);
  std::vector<EdgeUse> uses;
  std::vector<std::array<int, 2>> directed;
  uses.reserve(static_cast<std::size_t>(nf) * 3);
  directed.reserve(static_cast<std::size_t>(nf) * 3);
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int u = F(f, k), v = F(f, (k + 1) % 3);
      if (u == v) continue;
      uses.push_back({std::min(u, v), std::max(u, v), f});
      directed.push_back({u, v});
    }
  }
  std::sort(uses.begin(), uses.end());
  std::sort(directed.begin(), directed.end());
  r.consistently_oriented = std::adjacent_find(directed.begin(), directed.end()) == directed.end();

  const std::vector<int> component = components_from_uses(uses, nf);
  r.components = nf > 0 ? *std::max_element(component.begin(), component.end()) + 1 : 0;
  std::vector<int> comp_edges(static_cast<size_t>(r.components), 0);
  std::vector<char> comp_closed(static_cast<size_t>(r.components), 1);
  double length_sum = 0.0;  // over the unique edges in (a, b) order: mean_edge_length's sum
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].a == uses[i].a && uses[j].b == uses[i].b) ++j;
    const size_t n = j - i;
    const int c = component[static_cast<size_t>(uses[i].face)];
    ++r.num_edges;
    ++comp_edges[static_cast<size_t>(c)];
    if (n == 1) ++r.boundary_edges;
    if (n > 2) ++r.non_manifold_edges;
    if (n != 2) comp_closed[static_cast<size_t>(c)] = 0;
    length_sum += (mesh.V.row(uses[i].a) - mesh.V.row(uses[i].b)).norm();
    i = j;
  }
  const double mean_length = r.num_edges > 0 ? length_sum / static_cast<double>(r.num_edges) : 0.0;

  // The faces of each vertex (ascending, a face once), as offsets into one array.
  std::vector<int> offset(static_cast<std::size_t>(nv) + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (k == 0 || (F(f, k) != F(f, 0) && (k == 1 || F(f, 2) != F(f, 1)))) ++offset[static_cast<std::size_t>(F(f, k)) + 1];
  for (int v = 0; v < nv; ++v) offset[static_cast<std::size_t>(v) + 1] += offset[static_cast<std::size_t>(v)];
  std::vector<int> vertex_face(static_cast<std::size_t>(offset.back()));
  {
    std::vector<int> fill(offset.begin(), offset.end() - 1);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        if (k == 0 || (F(f, k) != F(f, 0) && (k == 1 || F(f, 2) != F(f, 1))))
          vertex_face[static_cast<std::size_t>(fill[static_cast<std::size_t>(F(f, k))]++)] = f;
  }
  std::vector<int> comp_vertices(static_cast<size_t>(r.components), 0);
  std::vector<int> comp_faces(static_cast<size_t>(r.components), 0);
  for (int f = 0; f < nf; ++f) ++comp_faces[static_cast<size_t>(component[static_cast<size_t>(f)])];
  int referenced = 0;
  std::vector<int> comps;
  std::vector<std::array<int, 2>> spokes;
  std::vector<int> parent;
  for (int v = 0; v < nv; ++v) {
    const int* faces = vertex_face.data() + offset[static_cast<std::size_t>(v)];
    const std::size_t count = static_cast<std::size_t>(offset[static_cast<std::size_t>(v) + 1] - offset[static_cast<std::size_t>(v)]);
    if (count == 0) {
      ++r.unreferenced_vertices;
      continue;
    }
    ++referenced;
    comps.clear();
    for (std::size_t i = 0; i < count; ++i) comps.push_back(component[static_cast<size_t>(faces[i])]);
    std::sort(comps.begin(), comps.end());
    comps.erase(std::unique(comps.begin(), comps.end()), comps.end());
    for (int c : comps) ++comp_vertices[static_cast<size_t>(c)];
    if (!is_single_fan(F, v, faces, count, spokes, parent)) ++r.non_manifold_vertices;
  }
  r.euler_characteristic = referenced - r.num_edges + nf;

  r.genus = r.components > 0 ? 0 : -1;
  for (int c = 0; c < r.components; ++c) {
    const size_t ci = static_cast<size_t>(c);
    const int chi = comp_vertices[ci] - comp_edges[ci] + comp_faces[ci];
    const int g = comp_closed[ci] && chi % 2 == 0 ? (2 - chi) / 2 : -1;
    r.component_genus.push_back(g);
    r.genus = (g < 0 || r.genus < 0) ? -1 : r.genus + g;
  }

  r.signed_volume = signed_volume(mesh);
  r.outward = r.signed_volume > 0.0;
  r.degenerate_faces = static_cast<int>(degenerate_faces_at(mesh, face_areas(mesh), options.degenerate_relative_area, mean_length).size());
  r.duplicate_faces = static_cast<int>(duplicate_faces(F).size());
  if (options.find_self_intersections) r.self_intersections = self_intersections(mesh);
  return r;
}

bool MeshReport::fe_ready() const {
  return num_faces > 0 && boundary_edges == 0 && non_manifold_edges == 0 &&
         non_manifold_vertices == 0 && components == 1 && genus == 0 && consistently_oriented &&
         outward && degenerate_faces == 0 && duplicate_faces == 0 && self_intersections.empty();
}

std::string MeshReport::summary() const {
  std::ostringstream s;
  s << "V " << num_vertices << " F " << num_faces << " E " << num_edges << " | ";
  s << (boundary_edges == 0 ? "closed" : std::to_string(boundary_edges) + " boundary edges");
  s << (non_manifold_edges + non_manifold_vertices == 0
            ? " manifold"
            : " non-manifold (" + std::to_string(non_manifold_edges) + " edges, " +
                  std::to_string(non_manifold_vertices) + " vertices)");
  s << " | " << components << (components == 1 ? " component" : " components") << " genus " << genus
    << " chi " << euler_characteristic << " | ";
  s << (consistently_oriented ? "consistent" : "inconsistent") << ' '
    << (outward ? "outward" : "inward") << " vol " << signed_volume << " | ";
  s << degenerate_faces << " degenerate " << duplicate_faces << " duplicate "
    << unreferenced_vertices << " unreferenced " << self_intersections.size()
    << " self-intersecting pairs | " << (fe_ready() ? "FE-ready" : "not FE-ready");
  return s.str();
}

}  // namespace pm::geo
