#include "geometry/marching_cubes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {
namespace {

// ---- The case table, derived from the face rule (see the header) -------------------------------
// Corner c of a cell sits at (c & 1, (c >> 1) & 1, (c >> 2) & 1). Edge e joins corners
// kEdge[e][0] -> kEdge[e][0] | (1 << axis), axis = e / 4: x edges 0-3, y edges 4-7, z edges 8-11.
constexpr int kEdge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                              {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

struct CaseTable {
  std::array<std::array<std::int8_t, 36>, 256> tri{};  // up to 12 triangles of edge ids
  std::array<std::uint8_t, 256> count{};               // triangles per case
};

Eigen::Vector3d corner_pos(int c) { return {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; }
Eigen::Vector3d edge_mid(int e) { return 0.5 * (corner_pos(kEdge[e][0]) + corner_pos(kEdge[e][1])); }
bool on_face(int e, int axis, int side) {
  return ((kEdge[e][0] >> axis) & 1) == side && ((kEdge[e][1] >> axis) & 1) == side;
}
bool share_face(int e1, int e2) {
  for (int a = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s)
      if (on_face(e1, a, s) && on_face(e2, a, s)) return true;
  return false;
}

CaseTable build_case_table() {
  CaseTable table;
  for (int cs = 0; cs < 256; ++cs) {
    auto inside = [cs](int c) { return (cs >> c) & 1; };
    auto crossed = [&](int e) { return inside(kEdge[e][0]) != inside(kEdge[e][1]); };
    std::array<int, 12> next;
    next.fill(-1);
    // Face segments, directed so that the inside corners are on the right seen from outside the
    // cell: chained into loops and fanned, this makes triangle normals point away from the inside.
    for (int a = 0; a < 3; ++a) {
      for (int s = 0; s < 2; ++s) {
        std::vector<int> face_edges, crossings;
        for (int e = 0; e < 12; ++e)
          if (on_face(e, a, s)) face_edges.push_back(e);
        for (int e : face_edges)
          if (crossed(e)) crossings.push_back(e);
        std::vector<std::array<int, 2>> segments;
        if (crossings.size() == 2) {
          segments.push_back({crossings[0], crossings[1]});
        } else if (crossings.size() == 4) {  // ambiguous: cut off each inside corner separately
          for (int c = 0; c < 8; ++c) {
            if (((c >> a) & 1) != s || !inside(c)) continue;
            std::vector<int> at_corner;
            for (int e : face_edges)
              if (kEdge[e][0] == c || kEdge[e][1] == c) at_corner.push_back(e);
            segments.push_back({at_corner[0], at_corner[1]});
          }
        }
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        normal[a] = s ? 1.0 : -1.0;
        for (auto [e1, e2] : segments) {
          const int q = inside(kEdge[e1][0]) ? kEdge[e1][0] : kEdge[e1][1];
          const Eigen::Vector3d p1 = edge_mid(e1), p2 = edge_mid(e2);
          if ((p2 - p1).cross(corner_pos(q) - p1).dot(normal) > 0) std::swap(e1, e2);
          PELVIMESH_ASSERT(next[e1] == -1);
          next[e1] = e2;
        }
      }
    }
    std::array<bool, 12> seen{};
    int t = 0;
    for (int start = 0; start < 12; ++start) {
      if (next[start] < 0 || seen[start]) continue;
      std::vector<int> loop;
      for (int e = start; !seen[e]; e = next[e]) {
        seen[e] = true;
        loop.push_back(e);
      }
      const int n = static_cast<int>(loop.size());
      PELVIMESH_ASSERT(n >= 3);
      // A fan apex none of whose diagonals lies on a cube face: a diagonal on a face could be
      // made by the neighbouring cell too, and the edge would then have four triangles.
      int apex = -1;
      for (int a = 0; a < n && apex < 0; ++a) {
        bool ok = true;
        for (int i = 2; i < n - 1; ++i) ok = ok && !share_face(loop[a], loop[(a + i) % n]);
        if (ok) apex = a;
      }
      PELVIMESH_ASSERT(apex >= 0);
      for (int i = 1; i < n - 1; ++i) {
        table.tri[cs][3 * t + 0] = static_cast<std::int8_t>(loop[apex]);
        table.tri[cs][3 * t + 1] = static_cast<std::int8_t>(loop[(apex + i) % n]);
        table.tri[cs][3 * t + 2] = static_cast<std::int8_t>(loop[(apex + i + 1) % n]);
        ++t;
      }
    }
    table.count[cs] = static_cast<std::uint8_t>(t);
  }
  return table;
}

const CaseTable& case_table() {
  static const CaseTable table = build_case_table();
  return table;
}

// ---- Padded planes, classified on the fly ---------------------------------------------------------
// Padded grid: W = nx + 2, H = ny + 2, D = nz + 2; padded (i, j, k) is voxel (i-1, j-1, k-1).
// A plane is W*H inside flags (padding 0) and H row flags (row has an inside voxel). Planes are
// classified when needed instead of copying the whole volume: a padded copy costs more in page
// faults than the extraction itself.
struct Grid {
  int W = 0, H = 0, D = 0;
};

struct Plane {
  std::vector<std::uint8_t> in, rows;
};

template <class T, class IsInside>
void classify_plane(const std::array<int, 3>& dims, const Grid& g, int k, const T* data, IsInside is_inside,
                    Plane& out) {
  out.in.resize(static_cast<std::size_t>(g.W) * g.H);
  out.rows.resize(g.H);
  if (k == 0 || k == g.D - 1) {
    std::fill(out.in.begin(), out.in.end(), 0);
    std::fill(out.rows.begin(), out.rows.end(), 0);
    return;
  }
  std::fill(out.in.begin(), out.in.begin() + g.W, 0);
  std::fill(out.in.end() - g.W, out.in.end(), 0);
  out.rows.front() = out.rows.back() = 0;
  for (int j = 0; j < dims[1]; ++j) {
    std::uint8_t* __restrict row = out.in.data() + static_cast<std::size_t>(g.W) * (j + 1);
    const T* __restrict src = data + static_cast<std::size_t>(dims[0]) * (j + static_cast<std::size_t>(dims[1]) * (k - 1));
    row[0] = row[g.W - 1] = 0;
    const int n = dims[0];
    for (int i = 0; i < n; ++i) row[i + 1] = is_inside(src[i]);  // vectorised
    std::uint8_t any = 0;
    for (int i = 0; i < n; ++i) any |= row[i + 1];
    out.rows[j + 1] = any;
  }
}

// Eight inside flags at once, for skipping runs of uniform voxels.
constexpr std::uint64_t kAllOnes = 0x0101010101010101ULL;
std::uint64_t load8(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, 8);
  return w;
}

// Crossed x and y edges of one padded plane, numbered from `base` in scan order (row j, then i,
// x edge before y edge). Writes ids into xid/yid (W*H; entries of uncrossed edges are left
// untouched and never read) and calls emit(id, i, j, axis) for each.
template <class Emit>
int number_plane_edges(const Grid& g, const Plane& pl, int base, int* xid, int* yid, Emit emit) {
  const std::uint8_t* c = pl.in.data();
  int id = base;
  for (int j = 0; j < g.H; ++j) {
    const bool next_row = j + 1 < g.H && pl.rows[j + 1];
    if (!pl.rows[j] && !next_row) continue;
    const std::uint8_t* r = c + static_cast<std::size_t>(g.W) * j;
    for (int i = 0; i < g.W; ++i) {
      // No crossing on the x edges i..i+7 nor the y edges i..i+7: skip them.
      if (i + 9 <= g.W && j + 1 < g.H) {
        const std::uint64_t w = load8(r + i);
        if (w == load8(r + i + 1) && w == load8(r + i + g.W)) {
          i += 7;
          continue;
        }
      }
      const std::size_t at = static_cast<std::size_t>(g.W) * j + i;
      if (i + 1 < g.W && r[i] != r[i + 1]) {
        xid[at] = id;
        emit(id++, i, j, 0);
      }
      if (j + 1 < g.H && r[i] != r[i + g.W]) {
        yid[at] = id;
        emit(id++, i, j, 1);
      }
    }
  }
  return id - base;
}

// Crossed z edges between two consecutive padded planes.
template <class Emit>
int number_z_edges(const Grid& g, const Plane& p0, const Plane& p1, int base, int* zid, Emit emit) {
  const std::uint8_t* c0 = p0.in.data();
  const std::uint8_t* c1 = p1.in.data();
  int id = base;
  for (int j = 0; j < g.H; ++j) {
    if (!p0.rows[j] && !p1.rows[j]) continue;
    for (int i = 0; i < g.W; ++i) {
      const std::size_t at = static_cast<std::size_t>(g.W) * j + i;
      if (i + 8 <= g.W && load8(c0 + at) == load8(c1 + at)) {
        i += 7;
        continue;
      }
      if (c0[at] != c1[at]) {
        zid[at] = id;
        emit(id++, i, j, 2);
      }
    }
  }
  return id - base;
}

// Per-thread scratch, reused across calls (contents never carry meaning between layers).
struct Scratch {
  Plane planes[2];
  std::vector<int> ids;
};
Scratch& thread_scratch() {
  thread_local Scratch scratch;
  return scratch;
}

// is_inside(sample value) -> 0/1; edge_t(i, j, k, axis): interpolation parameter on the padded edge
// from (i, j, k) along axis.
template <class T, class IsInside, class EdgeT>
Mesh extract(const Volume<T>& vol, IsInside is_inside, EdgeT edge_t) {
  const std::array<int, 3>& dims = vol.dims;
  const Eigen::Matrix4d& voxel_to_world = vol.voxel_to_world;
  const T* data = vol.data.data();
  const CaseTable& table = case_table();
  const Grid g{dims[0] + 2, dims[1] + 2, dims[2] + 2};
  const int layers = g.D - 1;  // cell layer k lies between padded planes k and k + 1
  const std::size_t plane_size = static_cast<std::size_t>(g.W) * g.H;
  auto no_emit = [](int, int, int, int) {};

  // Pass 1: vertices owned by each layer (x/y edges of plane k, z edges from k to k + 1).
  std::vector<int> plane_count(g.D, 0), z_count(layers, 0);
  parallel_for(layers, 16, [&](std::ptrdiff_t k0, std::ptrdiff_t k1) {
    Scratch& s = thread_scratch();
    s.ids.resize(plane_size * 5);
    Plane* cur = &s.planes[0];
    Plane* next = &s.planes[1];
    classify_plane(dims, g, static_cast<int>(k0), data, is_inside, *cur);
    for (int k = static_cast<int>(k0); k < k1; ++k) {
      classify_plane(dims, g, k + 1, data, is_inside, *next);
      plane_count[k] = number_plane_edges(g, *cur, 0, s.ids.data(), s.ids.data() + plane_size, no_emit);
      z_count[k] = number_z_edges(g, *cur, *next, 0, s.ids.data(), no_emit);
      std::swap(cur, next);
    }
  });
  std::vector<int> offset(layers + 1, 0);
  for (int k = 0; k < layers; ++k) offset[k + 1] = offset[k] + plane_count[k] + z_count[k];

  // Pass 2: vertex positions and triangles, per layer.
  const int num_vertices = offset[layers];
  const Eigen::Matrix3d A = voxel_to_world.topLeftCorner<3, 3>();
  const Eigen::Vector3d b = voxel_to_world.block<3, 1>(0, 3);
  MatX3d V(num_vertices, 3);
  std::vector<std::vector<int>> layer_faces(layers);
  parallel_for(layers, 16, [&](std::ptrdiff_t k0, std::ptrdiff_t k1) {
    Scratch& s = thread_scratch();
    s.ids.resize(plane_size * 5);
    int* xid0 = s.ids.data();
    int* yid0 = xid0 + plane_size;
    int* xid1 = yid0 + plane_size;
    int* yid1 = xid1 + plane_size;
    int* zid = yid1 + plane_size;
    Plane* cur = &s.planes[0];
    Plane* next = &s.planes[1];
    auto emitter = [&](int plane) {
      return [&, plane](int id, int i, int j, int axis) {
        Eigen::Vector3d x(i - 1.0, j - 1.0, plane - 1.0);
        x[axis] += edge_t(i, j, plane, axis);
        V.row(id) = (A * x + b).transpose();
      };
    };
    classify_plane(dims, g, static_cast<int>(k0), data, is_inside, *cur);
    number_plane_edges(g, *cur, offset[k0], xid0, yid0, emitter(static_cast<int>(k0)));
    for (int k = static_cast<int>(k0); k < k1; ++k) {
      // Plane k was numbered as the previous layer's plane k + 1 (or just above, at chunk start).
      classify_plane(dims, g, k + 1, data, is_inside, *next);
      number_z_edges(g, *cur, *next, offset[k] + plane_count[k], zid, emitter(k));
      if (k + 1 < k1)  // plane k + 1's vertices belong to layer k + 1, in this chunk
        number_plane_edges(g, *next, offset[k + 1], xid1, yid1, emitter(k + 1));
      else
        number_plane_edges(g, *next, offset[k + 1], xid1, yid1, no_emit);

      std::vector<int>& faces = layer_faces[k];
      faces.reserve(static_cast<std::size_t>(6) * (plane_count[k] + z_count[k]));
      const std::uint8_t* c0 = cur->in.data();
      const std::uint8_t* c1 = next->in.data();
      const std::size_t W = static_cast<std::size_t>(g.W);
      for (int j = 0; j + 1 < g.H; ++j) {
        if (!cur->rows[j] && !cur->rows[j + 1] && !next->rows[j] && !next->rows[j + 1]) continue;
        const std::size_t r = W * j;
        // Corners x = i of the cell, as bits 0 (y0 z0), 1 (y1 z0), 2 (y0 z1), 3 (y1 z1).
        auto column = [&](std::size_t a) {
          return c0[a] | (c0[a + W] << 1) | (c1[a] << 2) | (c1[a + W] << 3);
        };
        // 8 cells in a row whose 36 corners are all inside or all outside: skip them.
        auto uniform8 = [&](std::size_t a) {
          const std::uint64_t w[8] = {load8(c0 + a), load8(c0 + a + 1), load8(c0 + a + W), load8(c0 + a + W + 1),
                                      load8(c1 + a), load8(c1 + a + 1), load8(c1 + a + W), load8(c1 + a + W + 1)};
          std::uint64_t all = w[0], any = w[0];
          for (int q = 1; q < 8; ++q) {
            all &= w[q];
            any |= w[q];
          }
          return any == 0 || all == kAllOnes;
        };
        int left = column(r);
        for (int i = 0; i + 1 < g.W; ++i) {
          const std::size_t a = r + i;
          if (i + 9 <= g.W && uniform8(a)) {
            i += 7;
            left = column(a + 8);
            continue;
          }
          const int right = column(a + 1);
          // Cell corner bits: x in bit 0, y in bit 1, z in bit 2.
          const int cs = (left & 1) | ((right & 1) << 1) | ((left & 2) << 1) | ((right & 2) << 2) |
                         ((left & 4) << 2) | ((right & 4) << 3) | ((left & 8) << 3) | ((right & 8) << 4);
          left = right;
          if (cs == 0 || cs == 255) continue;
          const int ids[12] = {xid0[a], xid0[a + W], xid1[a], xid1[a + W], yid0[a], yid0[a + 1],
                               yid1[a], yid1[a + 1], zid[a], zid[a + 1], zid[a + W], zid[a + W + 1]};
          const std::int8_t* tri = table.tri[cs].data();
          for (int t = 0; t < 3 * table.count[cs]; ++t) faces.push_back(ids[tri[t]]);
        }
      }
      std::swap(xid0, xid1);
      std::swap(yid0, yid1);
      std::swap(cur, next);
    }
  });

  Mesh mesh;
  std::size_t total = 0;
  for (const auto& f : layer_faces) total += f.size();
  mesh.F.resize(static_cast<Eigen::Index>(total / 3), 3);
  const bool flip = A.determinant() < 0;
  Eigen::Index row = 0;
  for (const auto& f : layer_faces) {
    for (std::size_t t = 0; t < f.size(); t += 3, ++row) {
      mesh.F(row, 0) = f[t];
      mesh.F(row, 1) = flip ? f[t + 2] : f[t + 1];
      mesh.F(row, 2) = flip ? f[t + 1] : f[t + 2];
    }
  }
  mesh.V = std::move(V);
  return mesh;
}

template <class T>
void validate(const Volume<T>& vol, const char* what) {
  const auto& d = vol.dims;
  if (d[0] < 0 || d[1] < 0 || d[2] < 0)
    throw InputError(std::string(what) + ": negative dimensions");
  if (vol.data.size() != static_cast<std::size_t>(d[0]) * d[1] * d[2])
    throw InputError(std::string(what) + ": data size does not match dims");
  const double det = vol.voxel_to_world.template topLeftCorner<3, 3>().determinant();
  if (!std::isfinite(det) || det == 0.0)
    throw InputError(std::string(what) + ": voxel_to_world is singular");
}

constexpr double kMinT = 1e-3;

}  // namespace

Mesh marching_cubes(const ScalarField& field, float iso) {
  validate(field, "marching_cubes field");
  if (!std::isfinite(iso)) throw InputError("marching_cubes iso: must be finite");
  const float* v = field.data.data();
  const int nx = field.dims[0], ny = field.dims[1], nz = field.dims[2];
  auto edge_t = [&](int i, int j, int k, int axis) {
    const int i1 = i + (axis == 0), j1 = j + (axis == 1), k1 = k + (axis == 2);
    const bool real0 = i >= 1 && j >= 1 && k >= 1 && i <= nx && j <= ny && k <= nz;
    const bool real1 = i1 >= 1 && j1 >= 1 && k1 >= 1 && i1 <= nx && j1 <= ny && k1 <= nz;
    if (!real0 || !real1) return 0.5;
    const double a = v[field.index(i - 1, j - 1, k - 1)], b = v[field.index(i1 - 1, j1 - 1, k1 - 1)];
    const double t = (double(iso) - a) / (b - a);
    return std::isfinite(t) ? std::clamp(t, kMinT, 1.0 - kMinT) : 0.5;  // NaN/inf samples
  };
  return extract(field, [iso](float x) { return std::uint8_t(x < iso); }, edge_t);
}

Mesh marching_cubes(const Mask& mask) {
  validate(mask, "marching_cubes mask");
  return extract(mask, [](std::uint8_t x) { return std::uint8_t(x != 0); }, [](int, int, int, int) { return 0.5; });
}

}  // namespace pm::geo
