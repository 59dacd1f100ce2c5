#include "recon/phantom/phantom.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include <Eigen/Dense>

#include "common/error.h"
#include "geometry/mesh_measures.h"
#include "geometry/self_intersection.h"
#include "recon/phantom/rasterize.h"

namespace pm::phantom {

namespace {

Rng stream(std::uint64_t seed, int index, std::uint64_t k) { return Rng(seed).split(index).split(k); }

void translate(Implicit& shape, geo::Mesh& mesh, const Eigen::Vector3d& t) {
  shape.translate(t);
  mesh.V.rowwise() += t.transpose();
  round_to_float(mesh.V);
}

double clearance(const Implicit& a, const geo::Mesh& ma, const Implicit& b, const geo::Mesh& mb, double reach) {
  return std::min(min_value_at_vertices(a, mb, reach), min_value_at_vertices(b, ma, reach));
}

// Moves `mover` along unit `dir` in 1 mm steps until it clears every fixed organ.
Eigen::Vector3d separate(Implicit& mover, geo::Mesh& mesh, const std::vector<std::pair<const Implicit*, const geo::Mesh*>>& fixed,
                         const Eigen::Vector3d& dir, double clearance_mm) {
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  for (int step = 0; step < 300; ++step) {
    bool clear = true;
    for (const auto& [shape, m] : fixed) clear = clear && clearance(mover, mesh, *shape, *m, clearance_mm) >= clearance_mm;
    if (clear) return moved;
    translate(mover, mesh, dir);
    moved += dir;
  }
  throw InternalError("phantom: organs could not be separated");
}

Eigen::Vector3d centroid(const geo::Mesh& m) { return m.V.colwise().mean().transpose(); }

// Faces of `m` with a vertex inside box b.
std::vector<int> faces_in(const geo::Mesh& m, const Box& b) {
  std::vector<int> out;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = m.V.row(m.F(f, k)).transpose();
      if ((p.array() >= b.min.array()).all() && (p.array() <= b.max.array()).all()) {
        out.push_back(static_cast<int>(f));
        break;
      }
    }
  return out;
}

// Does a triangle of `a` touch a triangle of `b`? Exact (geo::self_intersections on the faces of
// each near the other's bounding box, keeping only pairs across the two meshes).
bool surfaces_touch(const geo::Mesh& a, const geo::Mesh& b) {
  Box ba = geo::bounding_box(a), bb = geo::bounding_box(b);
  ba.min.array() -= 1.0, ba.max.array() += 1.0, bb.min.array() -= 1.0, bb.max.array() += 1.0;
  if ((ba.min.array() > bb.max.array()).any() || (bb.min.array() > ba.max.array()).any()) return false;
  const std::vector<int> fa = faces_in(a, bb), fb = faces_in(b, ba);
  if (fa.empty() || fb.empty()) return false;
  geo::Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(static_cast<Eigen::Index>(fa.size() + fb.size()), 3);
  for (std::size_t i = 0; i < fa.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = a.F.row(fa[i]);
  for (std::size_t i = 0; i < fb.size(); ++i)
    m.F.row(static_cast<Eigen::Index>(fa.size() + i)) = b.F.row(fb[i]).array() + static_cast<int>(a.V.rows());
  const int split = static_cast<int>(fa.size());
  for (const auto& pair : geo::self_intersections(m))
    if ((pair[0] < split) != (pair[1] < split)) return true;
  return false;
}

}  // namespace

bool is_closed_genus0_outward(const geo::Mesh& m) {
  const Eigen::Index nf = m.F.rows(), nv = m.V.rows();
  if (nf == 0) return false;
  // Directed edges sorted by their undirected key: each key exactly twice, once per direction.
  std::vector<std::array<int, 3>> e;  // (min, max, forward)
  e.reserve(3 * nf);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      if (a == b || a < 0 || b < 0 || a >= nv || b >= nv) return false;
      e.push_back({std::min(a, b), std::max(a, b), a < b ? 1 : 0});
    }
  std::sort(e.begin(), e.end());
  if (e.size() % 2) return false;
  for (std::size_t i = 0; i < e.size(); i += 2) {
    if (e[i][0] != e[i + 1][0] || e[i][1] != e[i + 1][1] || e[i][2] == e[i + 1][2]) return false;
    if (i + 2 < e.size() && e[i + 2][0] == e[i][0] && e[i + 2][1] == e[i][1]) return false;
  }
  // One component over the vertices used.
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<char> used(nv, 0);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      used[m.F(f, k)] = 1;
      parent[find(m.F(f, k))] = find(m.F(f, (k + 1) % 3));
    }
  int roots = 0, vertices = 0;
  for (Eigen::Index v = 0; v < nv; ++v)
    if (used[v]) ++vertices, roots += find(static_cast<int>(v)) == v;
  const long long chi = vertices - static_cast<long long>(e.size() / 2) + nf;
  return roots == 1 && chi == 2 && geo::signed_volume(m) > 0.0;
}

Subject generate_subject(std::uint64_t seed, int index, const PhantomOptions& options) {
  if (!(options.mesh_spacing_mm > 0) || !(options.clearance_mm >= 0) || options.max_attempts < 1)
    throw InputError("phantom: mesh spacing must be > 0, clearance >= 0, attempts >= 1");
  const auto& L = options.labels;
  if (L[0] <= 0 || L[1] <= 0 || L[2] <= 0 || L[0] == L[1] || L[0] == L[2] || L[1] == L[2])
    throw InputError("phantom: labels must be > 0 and distinct");
  Subject s;
  s.index = index;
  std::array<std::unique_ptr<Implicit>, 3> organs;
  for (s.attempt = 0;; ++s.attempt) {
    if (s.attempt == options.max_attempts) throw InternalError("phantom: no valid anatomy after max_attempts");
    Rng rng = stream(seed, index, static_cast<std::uint64_t>(s.attempt));
    s.params = sample_anatomy(rng);
    organs = make_organs(s.params);
    bool valid = true;
    for (int o = 0; o < 3 && valid; ++o) {
      s.surfaces[o] = mesh_implicit(*organs[o], options.mesh_spacing_mm);
      valid = is_closed_genus0_outward(s.surfaces[o]);
    }
    if (valid) break;
  }
  auto& [bladder, uterus, rectum] = organs;
  auto& [bladder_mesh, uterus_mesh, rectum_mesh] = s.surfaces;
  Eigen::Vector3d away = centroid(uterus_mesh) - centroid(bladder_mesh);
  away.x() = 0.0;
  away = away.norm() > 1e-9 ? away.normalized() : Eigen::Vector3d::UnitZ();
  s.uterus_shift_mm = separate(*uterus, uterus_mesh, {{bladder.get(), &bladder_mesh}}, away, options.clearance_mm);
  s.rectum_shift_mm = separate(*rectum, rectum_mesh, {{bladder.get(), &bladder_mesh}, {uterus.get(), &uterus_mesh}},
                               -Eigen::Vector3d::UnitY(), options.clearance_mm);
  const double reach = 50.0;
  s.clearance_mm = {clearance(*bladder, bladder_mesh, *uterus, uterus_mesh, reach),
                    clearance(*bladder, bladder_mesh, *rectum, rectum_mesh, reach),
                    clearance(*uterus, uterus_mesh, *rectum, rectum_mesh, reach)};
  // The clearance test above is on vertices; confirm on the triangles themselves.
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (surfaces_touch(s.surfaces[a], s.surfaces[b])) throw InternalError("phantom: organ surfaces intersect");
  for (int o = 0; o < 3; ++o) s.volume_ml[o] = geo::signed_volume(s.surfaces[o]) / 1000.0;

  Rng grid_rng = stream(seed, index, 1000);
  const std::vector<const geo::Mesh*> meshes{&bladder_mesh, &uterus_mesh, &rectum_mesh};
  const ImageGrid grid = sagittal_mri_grid(meshes, options.mri, grid_rng);
  s.clean_labels = rasterize(meshes, {options.labels[0], options.labels[1], options.labels[2]}, grid,
                             {options.supersample});
  if (options.noise == NoiseLevel::none) {
    s.labels = s.clean_labels;
  } else {
    Rng noise_rng = stream(seed, index, 1001);
    s.labels = add_segmentation_noise(s.clean_labels, noise_preset(options.noise), noise_rng);
  }
  return s;
}

Json subject_json(const Subject& s) {
  Json j = Json::object();
  j["index"] = s.index;
  j["attempt"] = s.attempt;
  Json vol = Json::object();
  Json faces = Json::object();
  for (Organ o : kOrgans) {
    vol[organ_name(o)] = s.volume_ml[int(o)];
    faces[organ_name(o)] = static_cast<long long>(s.surfaces[int(o)].F.rows());
  }
  j["volume_ml"] = vol;
  j["faces"] = faces;
  Json cl = Json::object();
  cl["bladder_uterus"] = s.clearance_mm[0];
  cl["bladder_rectum"] = s.clearance_mm[1];
  cl["uterus_rectum"] = s.clearance_mm[2];
  j["min_clearance_mm"] = cl;
  j["uterus_shift_mm"] = Json::array({s.uterus_shift_mm.x(), s.uterus_shift_mm.y(), s.uterus_shift_mm.z()});
  j["rectum_shift_mm"] = Json::array({s.rectum_shift_mm.x(), s.rectum_shift_mm.y(), s.rectum_shift_mm.z()});
  j["params"] = to_json(s.params);
  return j;
}

}  // namespace pm::phantom
