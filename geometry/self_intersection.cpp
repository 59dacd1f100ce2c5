#include "geometry/self_intersection.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {

namespace {

using Vec3 = Eigen::Vector3d;

constexpr double kRelativeTolerance = 1e-10;

struct Triangle {
  Vec3 p[3];
  Vec3 n;  // unit normal, right-hand rule over p[0], p[1], p[2]
};

// False when the triangle has zero area (its normal is undefined).
bool make_triangle(const Vec3& a, const Vec3& b, const Vec3& c, Triangle& t) {
  t.p[0] = a;
  t.p[1] = b;
  t.p[2] = c;
  const Vec3 n = (b - a).cross(c - a);
  const double len = n.norm();
  if (!(len > 0.0)) return false;
  t.n = n / len;
  return true;
}

int sign_with_tolerance(double x, double tol) { return x > tol ? 1 : (x < -tol ? -1 : 0); }

// Signed in-plane distance of x from the line u->v; positive on the left seen along n.
double distance_left_of(const Vec3& u, const Vec3& v, const Vec3& x, const Vec3& n) {
  const Vec3 e = v - u;
  return e.cross(x - u).dot(n) / e.norm();
}

// x (near the plane of t) inside the closed triangle, up to tol.
bool point_in_triangle(const Vec3& x, const Triangle& t, double tol) {
  for (int k = 0; k < 3; ++k) {
    if (distance_left_of(t.p[k], t.p[(k + 1) % 3], x, t.n) < -tol) return false;
  }
  return true;
}

// Two closed segments lying (up to tol) in the plane with unit normal n.
bool coplanar_segments_meet(const Vec3& p, const Vec3& q, const Vec3& u, const Vec3& v,
                            const Vec3& n, double tol) {
  const int d1 = sign_with_tolerance(distance_left_of(u, v, p, n), tol);
  const int d2 = sign_with_tolerance(distance_left_of(u, v, q, n), tol);
  if (d1 * d2 > 0) return false;
  const int d3 = sign_with_tolerance(distance_left_of(p, q, u, n), tol);
  const int d4 = sign_with_tolerance(distance_left_of(p, q, v, n), tol);
  if (d3 * d4 > 0) return false;
  if (d1 == 0 && d2 == 0) {
    // Collinear: do the parameter intervals of u and v along p->q overlap [0, 1]?
    const Vec3 d = q - p;
    const double len2 = d.squaredNorm();
    const double tu = (u - p).dot(d) / len2, tv = (v - p).dot(d) / len2;
    const double slack = tol / std::sqrt(len2);
    return std::max(std::min(tu, tv), 0.0) <= std::min(std::max(tu, tv), 1.0) + slack;
  }
  return true;
}

// Closed segment p-q against closed triangle t.
bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Triangle& t, double tol) {
  if ((q - p).norm() <= tol) return false;  // an edge shorter than the tolerance: no direction
  const double dp = t.n.dot(p - t.p[0]), dq = t.n.dot(q - t.p[0]);
  const int sp = sign_with_tolerance(dp, tol), sq = sign_with_tolerance(dq, tol);
  if (sp * sq > 0) return false;
  if (sp == 0 && sq == 0) {
    if (point_in_triangle(p, t, tol) || point_in_triangle(q, t, tol)) return true;
    for (int k = 0; k < 3; ++k) {
      if (coplanar_segments_meet(p, q, t.p[k], t.p[(k + 1) % 3], t.n, tol)) return true;
    }
    return false;
  }
  const Vec3 x = sp == 0 ? p : (sq == 0 ? q : Vec3(p + (dp / (dp - dq)) * (q - p)));
  return point_in_triangle(x, t, tol);
}

// All vertices of b strictly on one side of a's plane.
bool separated_by_plane(const Triangle& a, const Triangle& b, double tol) {
  int s[3];
  for (int k = 0; k < 3; ++k) s[k] = sign_with_tolerance(a.n.dot(b.p[k] - a.p[0]), tol);
  return (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0);
}

// Two closed triangles meet iff an edge of one meets the other: the endpoints of their overlap
// on the planes' common line (or, when coplanar, a boundary crossing or containment) lie on
// some edge.
bool triangles_meet(const Triangle& a, const Triangle& b, double tol) {
  if (separated_by_plane(a, b, tol) || separated_by_plane(b, a, tol)) return false;
  for (int k = 0; k < 3; ++k) {
    if (segment_hits_triangle(a.p[k], a.p[(k + 1) % 3], b, tol)) return true;
    if (segment_hits_triangle(b.p[k], b.p[(k + 1) % 3], a, tol)) return true;
  }
  return false;
}

double pair_tolerance(const Triangle& a, const Triangle& b) {
  Vec3 lo = a.p[0], hi = a.p[0];
  for (const Triangle* t : {&a, &b}) {
    for (const Vec3& x : t->p) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  return kRelativeTolerance * (hi - lo).maxCoeff();
}

Vec3 position(const Mesh& mesh, int v) { return mesh.V.row(v).transpose(); }

void check_faces(const Mesh& mesh, const char* who) {
  if (mesh.F.size() == 0) return;
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows()) {
    throw InputError(std::string(who) + ": face index outside [0, #V)");
  }
}

bool has_repeated_index(const Mesh& mesh, int f) {
  return mesh.F(f, 0) == mesh.F(f, 1) || mesh.F(f, 1) == mesh.F(f, 2) ||
         mesh.F(f, 0) == mesh.F(f, 2);
}

// Faces f and g with their (non-degenerate) triangles a and b.
bool faces_meet(const Mesh& mesh, int f, const Triangle& a, int g, const Triangle& b) {
  const double tol = pair_tolerance(a, b);
  // Corner ka of f equals corner kb of g?
  int shared = 0, fa[3] = {-1, -1, -1}, gb[3] = {-1, -1, -1};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (mesh.F(f, i) == mesh.F(g, j)) {
        fa[shared] = i;
        gb[shared] = j;
        ++shared;
      }
    }
  }
  if (shared == 0) return triangles_meet(a, b, tol);
  if (shared == 3) return true;  // the same three vertices: coincident faces
  if (shared == 1) {
    // Their intersection is convex and holds the shared corner s; it holds more iff the edge
    // opposite s in one triangle meets the other (walk from s along the common line: the
    // nearer exit point lies on an opposite edge and inside the other triangle).
    const int i = fa[0], j = gb[0];
    return segment_hits_triangle(a.p[(i + 1) % 3], a.p[(i + 2) % 3], b, tol) ||
           segment_hits_triangle(b.p[(j + 1) % 3], b.p[(j + 2) % 3], a, tol);
  }
  // Shared edge s-t: off the common plane they meet only along it; in one plane they overlap
  // iff the two opposite corners lie on the same side of the edge line.
  const int opposite_f = 3 - fa[0] - fa[1], opposite_g = 3 - gb[0] - gb[1];
  const Vec3& s = a.p[fa[0]];
  const Vec3& t = a.p[fa[1]];
  const Vec3& c = b.p[opposite_g];
  if (sign_with_tolerance(a.n.dot(c - s), tol) != 0) return false;
  const int side_f = sign_with_tolerance(distance_left_of(s, t, a.p[opposite_f], a.n), tol);
  const int side_g = sign_with_tolerance(distance_left_of(s, t, c, a.n), tol);
  return side_f * side_g > 0;
}

// False for a face that is skipped: a repeated index or zero area.
bool face_triangle(const Mesh& mesh, int f, Triangle& t) {
  if (has_repeated_index(mesh, f)) return false;
  return make_triangle(position(mesh, mesh.F(f, 0)), position(mesh, mesh.F(f, 1)),
                       position(mesh, mesh.F(f, 2)), t);
}

// Uniform grid over the face boxes, cells in CSR form (faces ascending in each cell).
struct FaceGrid {
  Vec3 origin;
  double cell = 1.0;
  Eigen::Vector3i dims;
  std::vector<int> start;  // cells + 1
  std::vector<int> faces;

  Eigen::Vector3i cell_of(const Vec3& x) const {
    Eigen::Vector3i c;
    for (int d = 0; d < 3; ++d) {
      const double r = std::floor((x(d) - origin(d)) / cell);
      c(d) = static_cast<int>(std::clamp(r, 0.0, static_cast<double>(dims(d) - 1)));
    }
    return c;
  }
  int linear(const Eigen::Vector3i& c) const { return (c(2) * dims(1) + c(1)) * dims(0) + c(0); }
};

struct Box {
  Vec3 lo, hi;
  bool valid;
};

FaceGrid build_grid(const std::vector<Box>& boxes) {
  FaceGrid g;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  double extent_sum = 0.0;
  int valid = 0;
  for (const Box& b : boxes) {
    if (!b.valid) continue;
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
    extent_sum += (b.hi - b.lo).maxCoeff();
    ++valid;
  }
  g.origin = lo;
  g.dims = Eigen::Vector3i::Ones();
  if (valid > 0) {
    const Vec3 span = hi - lo;
    g.cell = std::max(extent_sum / valid, 1e-300);
    // Keep the grid at most ~4 cells per face; grow the cell when the boxes are tiny.
    const double max_cells = 4.0 * valid + 64.0;
    while (true) {
      double cells = 1.0;
      for (int d = 0; d < 3; ++d) cells *= std::floor(span(d) / g.cell) + 1.0;
      if (cells <= max_cells) break;
      g.cell *= 1.5;
    }
    for (int d = 0; d < 3; ++d) g.dims(d) = static_cast<int>(std::floor(span(d) / g.cell)) + 1;
  }
  const int num_cells = g.dims.prod();
  std::vector<int> count(static_cast<size_t>(num_cells) + 1, 0);
  auto for_cells = [&](const Box& b, auto&& fn) {
    const Eigen::Vector3i c0 = g.cell_of(b.lo), c1 = g.cell_of(b.hi);
    for (int z = c0(2); z <= c1(2); ++z)
      for (int y = c0(1); y <= c1(1); ++y)
        for (int x = c0(0); x <= c1(0); ++x) fn(g.linear(Eigen::Vector3i(x, y, z)));
  };
  for (const Box& b : boxes) {
    if (b.valid) for_cells(b, [&](int cell) { ++count[static_cast<size_t>(cell) + 1]; });
  }
  for (int c = 0; c < num_cells; ++c)
    count[static_cast<size_t>(c) + 1] += count[static_cast<size_t>(c)];
  g.start = count;
  g.faces.resize(static_cast<size_t>(count.back()));
  for (size_t f = 0; f < boxes.size(); ++f) {
    if (!boxes[f].valid) continue;
    for_cells(boxes[f], [&](int cell) {
      g.faces[static_cast<size_t>(count[static_cast<size_t>(cell)]++)] = int(f);
    });
  }
  return g;
}

}  // namespace

bool triangles_intersect(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& q0,
                         const Vec3& q1, const Vec3& q2) {
  Triangle a, b;
  if (!make_triangle(p0, p1, p2, a) || !make_triangle(q0, q1, q2, b)) return false;
  return triangles_meet(a, b, pair_tolerance(a, b));
}

bool faces_intersect(const Mesh& mesh, int f, int g) {
  check_faces(mesh, "faces_intersect");
  if (f < 0 || g < 0 || f >= mesh.F.rows() || g >= mesh.F.rows() || f == g) {
    throw InputError("faces_intersect: need two different face indices in [0, #F)");
  }
  Triangle a, b;
  if (!face_triangle(mesh, f, a) || !face_triangle(mesh, g, b)) return false;
  return faces_meet(mesh, f, a, g, b);
}

std::vector<std::array<int, 2>> self_intersections(const Mesh& mesh) {
  check_faces(mesh, "self_intersections");
  const int nf = static_cast<int>(mesh.F.rows());
  std::vector<Box> boxes(static_cast<size_t>(nf));
  std::vector<Triangle> tris(static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f) {
    Box& b = boxes[static_cast<size_t>(f)];
    b.lo = b.hi = position(mesh, mesh.F(f, 0));
    for (int k = 1; k < 3; ++k) {
      b.lo = b.lo.cwiseMin(position(mesh, mesh.F(f, k)));
      b.hi = b.hi.cwiseMax(position(mesh, mesh.F(f, k)));
    }
    // Pad so that pairs touching within the tolerance stay candidates.
    const double pad = 2.0 * kRelativeTolerance * (b.hi - b.lo).maxCoeff();
    b.lo.array() -= pad;
    b.hi.array() += pad;
    b.valid = face_triangle(mesh, f, tris[static_cast<size_t>(f)]);
  }
  const FaceGrid grid = build_grid(boxes);

  std::vector<std::vector<int>> hits(static_cast<size_t>(nf));
  pm::parallel_for(nf, 256, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t fi = begin; fi < end; ++fi) {
      const int f = static_cast<int>(fi);
      const Box& bf = boxes[static_cast<size_t>(f)];
      if (!bf.valid) continue;
      const Eigen::Vector3i c0 = grid.cell_of(bf.lo), c1 = grid.cell_of(bf.hi);
      auto& out = hits[static_cast<size_t>(f)];
      for (int z = c0(2); z <= c1(2); ++z)
        for (int y = c0(1); y <= c1(1); ++y)
          for (int x = c0(0); x <= c1(0); ++x) {
            const int cell = grid.linear(Eigen::Vector3i(x, y, z));
            for (int i = grid.start[static_cast<size_t>(cell)];
                 i < grid.start[static_cast<size_t>(cell) + 1]; ++i) {
              const int g = grid.faces[static_cast<size_t>(i)];
              if (g <= f) continue;
              const Box& bg = boxes[static_cast<size_t>(g)];
              if ((bf.lo.array() > bg.hi.array()).any() || (bg.lo.array() > bf.hi.array()).any())
                continue;
              // Test each pair once: in the cell holding the low corner of the boxes' overlap.
              if (grid.linear(grid.cell_of(bf.lo.cwiseMax(bg.lo))) != cell) continue;
              if (faces_meet(mesh, f, tris[static_cast<size_t>(f)], g,
                             tris[static_cast<size_t>(g)])) {
                out.push_back(g);
              }
            }
          }
      std::sort(out.begin(), out.end());
    }
  });

  std::vector<std::array<int, 2>> pairs;
  for (int f = 0; f < nf; ++f) {
    for (int g : hits[static_cast<size_t>(f)]) pairs.push_back({f, g});
  }
  return pairs;
}

}  // namespace pm::geo
