#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/parallel.h"
#include "common/rng.h"
#include "geometry/marching_cubes.h"

using namespace pm::geo;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Topology {
  bool closed_oriented = false;  // every directed edge once, and its reverse once
  bool vertex_manifold = false;  // the faces around each vertex form one fan
  bool all_used = false;         // every vertex is in a face
  long euler = 0;
  int components = 0;
};

int find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

Topology topology(const Mesh& m) {
  Topology t;
  const int nv = static_cast<int>(m.V.rows()), nf = static_cast<int>(m.F.rows());
  std::vector<std::pair<int, int>> directed;
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) directed.push_back({m.F(f, k), m.F(f, (k + 1) % 3)});
  std::sort(directed.begin(), directed.end());
  bool ok = std::adjacent_find(directed.begin(), directed.end()) == directed.end();
  for (auto [a, b] : directed) {
    ok = ok && a != b && std::binary_search(directed.begin(), directed.end(), std::make_pair(b, a));
  }
  t.closed_oriented = ok;
  const long edges = static_cast<long>(directed.size()) / 2;
  std::vector<int> used(nv, 0);
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      used[m.F(f, k)] = 1;
      parent[find(parent, m.F(f, k))] = find(parent, m.F(f, (k + 1) % 3));
    }
  t.all_used = std::all_of(used.begin(), used.end(), [](int u) { return u == 1; });
  t.euler = nv - edges + nf;
  for (int v = 0; v < nv; ++v) t.components += find(parent, v) == v;
  // Vertex manifold: following "next outgoing edge" around a vertex visits all its faces.
  std::vector<std::vector<std::pair<int, int>>> fan(nv);  // (from, to) of the opposite edge
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) fan[m.F(f, k)].push_back({m.F(f, (k + 1) % 3), m.F(f, (k + 2) % 3)});
  t.vertex_manifold = true;
  for (int v = 0; v < nv && ok; ++v) {
    auto& ring = fan[v];
    std::sort(ring.begin(), ring.end());
    int at = ring[0].first;
    for (std::size_t step = 0; step < ring.size(); ++step) {
      auto it = std::lower_bound(ring.begin(), ring.end(), std::make_pair(at, -1));
      if (it == ring.end() || it->first != at) { t.vertex_manifold = false; break; }
      at = it->second;
    }
    t.vertex_manifold = t.vertex_manifold && at == ring[0].first;
    // A second fan would make the walk return early: check that the ring is one cycle.
    int len = 0;
    at = ring[0].first;
    do {
      auto it = std::lower_bound(ring.begin(), ring.end(), std::make_pair(at, -1));
      at = it->second;
      ++len;
    } while (at != ring[0].first && len <= static_cast<int>(ring.size()));
    t.vertex_manifold = t.vertex_manifold && len == static_cast<int>(ring.size());
  }
  return t;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

double area(const Mesh& m) {
  double s = 0;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    s += 0.5 * (b - a).cross(c - a).norm();
  }
  return s;
}

double min_triangle_area(const Mesh& m) {
  double s = 1e300;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    s = std::min(s, 0.5 * (b - a).cross(c - a).norm());
  }
  return s;
}

Eigen::Matrix4d scaling(double sx, double sy, double sz) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A(0, 0) = sx;
  A(1, 1) = sy;
  A(2, 2) = sz;
  return A;
}

ScalarField sphere_sdf(int n, double r, const Eigen::Matrix4d& A, const Eigen::Vector3d& c) {
  ScalarField f({n, n, n}, A);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) f.at(i, j, k) = static_cast<float>((f.world(i, j, k) - c).norm() - r);
  return f;
}

// Connected components of the padded grid, inside (6-connected) and outside (18-connected).
int digital_components(const Mask& m) {
  const int W = m.dims[0] + 2, H = m.dims[1] + 2, D = m.dims[2] + 2;
  auto in = [&](int i, int j, int k) {
    return m.contains(i - 1, j - 1, k - 1) && m.at(i - 1, j - 1, k - 1) != 0;
  };
  std::vector<int> label(static_cast<std::size_t>(W) * H * D, -1);
  int count = 0;
  for (int k = 0; k < D; ++k)
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        if (label[i + W * (j + H * k)] >= 0) continue;
        const bool inside = in(i, j, k);
        std::vector<std::array<int, 3>> stack{{i, j, k}};
        label[i + W * (j + H * k)] = count;
        while (!stack.empty()) {
          auto [a, b, c] = stack.back();
          stack.pop_back();
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int l1 = std::abs(dx) + std::abs(dy) + std::abs(dz);
                if (l1 == 0 || l1 > (inside ? 1 : 2)) continue;
                const int x = a + dx, y = b + dy, z = c + dz;
                if (x < 0 || y < 0 || z < 0 || x >= W || y >= H || z >= D) continue;
                auto& l = label[x + W * (y + H * z)];
                if (l >= 0 || in(x, y, z) != inside) continue;
                l = count;
                stack.push_back({x, y, z});
              }
        }
        ++count;
      }
  return count;
}

// Naive count of grid edges (of the padded grid) between an inside and an outside voxel.
long crossed_edges(const Mask& m) {
  auto in = [&](int i, int j, int k) { return m.contains(i, j, k) && m.at(i, j, k) != 0; };
  long n = 0;
  for (int k = -1; k <= m.dims[2]; ++k)
    for (int j = -1; j <= m.dims[1]; ++j)
      for (int i = -1; i <= m.dims[0]; ++i)
        n += (in(i, j, k) != in(i + 1, j, k)) + (in(i, j, k) != in(i, j + 1, k)) + (in(i, j, k) != in(i, j, k + 1));
  return n;
}

}  // namespace

TEST_CASE("marching_cubes: sphere SDF is a closed outward genus-0 surface") {
  const double r = 10.0;
  const ScalarField f = sphere_sdf(32, r, scaling(0.8, 0.8, 0.8), {12.4, 12.1, 12.6});
  const Mesh m = marching_cubes(f, 0.0f);
  const Topology t = topology(m);
  CHECK(t.closed_oriented);
  CHECK(t.vertex_manifold);
  CHECK(t.all_used);
  CHECK(t.euler == 2);
  CHECK(t.components == 1);
  const double vol = 4.0 / 3.0 * kPi * r * r * r;
  CHECK(signed_volume(m) == doctest::Approx(vol).epsilon(0.02));
  CHECK(area(m) == doctest::Approx(4 * kPi * r * r).epsilon(0.03));
  double worst = 0;
  for (int v = 0; v < m.V.rows(); ++v)
    worst = std::max(worst, std::abs((m.V.row(v).transpose() - Eigen::Vector3d(12.4, 12.1, 12.6)).norm() - r));
  CHECK(worst < 0.1);
}

TEST_CASE("marching_cubes: iso equal to samples gives no zero-area triangles") {
  ScalarField f({6, 6, 6}, Eigen::Matrix4d::Identity(), 1.0f);
  for (int k = 1; k < 5; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 5; ++i) f.at(i, j, k) = (i + j + k) % 2 ? 0.0f : -1.0f;
  const Mesh m = marching_cubes(f, 0.0f);  // samples == 0 are outside
  CHECK(m.F.rows() > 0);
  CHECK(topology(m).closed_oriented);
  CHECK(min_triangle_area(m) > 0.0);
  CHECK(signed_volume(m) > 0.0);
}

TEST_CASE("marching_cubes: a single voxel is a closed octahedron") {
  Mask mask({3, 3, 3}, scaling(2, 3, 4), 0);
  mask.at(1, 1, 1) = 1;
  const Mesh m = marching_cubes(mask);
  CHECK(m.V.rows() == 6);
  CHECK(m.F.rows() == 8);
  const Topology t = topology(m);
  CHECK(t.closed_oriented);
  CHECK(t.euler == 2);
  // Octahedron with half-axes 1, 1.5, 2 mm: volume 4/3 * 1 * 1.5 * 2.
  CHECK(signed_volume(m) == doctest::Approx(4.0));
}

TEST_CASE("marching_cubes: random masks are closed, oriented manifolds with the right shell count") {
  pm::Rng rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    Mask mask({6, 6, 6}, Eigen::Matrix4d::Identity(), 0);
    const double fill = trial < 1000 ? 0.5 : rng.uniform(0.1, 0.9);
    for (auto& v : mask.data) v = rng.uniform() < fill ? 1 : 0;
    const Mesh m = marching_cubes(mask);
    const Topology t = topology(m);
    REQUIRE(t.closed_oriented);
    REQUIRE(t.vertex_manifold);
    REQUIRE(t.all_used);
    // Welded: one vertex per crossed edge, at its midpoint (integer + 0.5 on exactly one axis).
    REQUIRE(m.V.rows() == crossed_edges(mask));
    bool midpoints = true;
    for (int v = 0; v < m.V.rows(); ++v) {
      const Eigen::Vector3d twice = 2.0 * m.V.row(v).transpose();
      int odd = 0;
      for (int a = 0; a < 3; ++a) odd += static_cast<long>(std::lround(twice[a])) % 2 != 0;
      midpoints = midpoints && (twice - twice.array().round().matrix()).norm() < 1e-12 && odd == 1;
    }
    REQUIRE(midpoints);
    // Shells: inside 6-components and outside 18-components alternate in a tree.
    REQUIRE(t.components == digital_components(mask) - 1);
    REQUIRE(t.euler % 2 == 0);
    REQUIRE(signed_volume(m) > 0.0);
  }
}

TEST_CASE("marching_cubes: random scalar fields are closed oriented manifolds") {
  pm::Rng rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    ScalarField f({5, 6, 7}, Eigen::Matrix4d::Identity());
    for (auto& v : f.data) v = static_cast<float>(rng.uniform(-1.0, 1.0));
    const Mesh m = marching_cubes(f, 0.1f);
    const Topology t = topology(m);
    REQUIRE(t.closed_oriented);
    REQUIRE(t.vertex_manifold);
    REQUIRE(signed_volume(m) > 0.0);
  }
}

TEST_CASE("marching_cubes: a mask touching the border is closed") {
  Mask mask({4, 5, 3}, Eigen::Matrix4d::Identity(), 1);
  const Mesh m = marching_cubes(mask);
  const Topology t = topology(m);
  CHECK(t.closed_oriented);
  CHECK(t.euler == 2);
  CHECK(signed_volume(m) > 0.0);
}

TEST_CASE("marching_cubes: anisotropic and negative-determinant affines give outward volumes") {
  // A ball of voxels; MC on a mask cuts corners, so its volume is a bit below the voxel count's.
  auto ball = [](const Eigen::Matrix4d& A, std::array<int, 3> dims, double r) {
    Mask mask(dims, A, 0);
    const Eigen::Vector3d c = mask.world((dims[0] - 1) / 2.0, (dims[1] - 1) / 2.0, (dims[2] - 1) / 2.0);
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i) mask.at(i, j, k) = (mask.world(i, j, k) - c).norm() < r;
    return mask;
  };
  Eigen::Matrix4d rotated = Eigen::Matrix4d::Identity();
  rotated.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() *
      Eigen::Vector3d(-0.9, 1.1, 1.3).asDiagonal();
  rotated.block<3, 1>(0, 3) = Eigen::Vector3d(-40, 12, 7);
  REQUIRE(rotated.topLeftCorner<3, 3>().determinant() < 0);
  const std::pair<Eigen::Matrix4d, std::array<int, 3>> cases[] = {
      {scaling(0.7, 0.7, 5.0), {60, 60, 12}}, {rotated, {40, 40, 40}}};
  for (const auto& [A, dims] : cases) {
    const Mask mask = ball(A, dims, 18.0);
    const double voxels = std::count(mask.data.begin(), mask.data.end(), 1) * mask.voxel_volume();
    const Mesh m = marching_cubes(mask);
    const Topology t = topology(m);
    CHECK(t.closed_oriented);
    CHECK(t.euler == 2);
    const double v = signed_volume(m);
    CHECK(v > 0.85 * voxels);
    CHECK(v < 1.0 * voxels);
  }
}

TEST_CASE("marching_cubes: deterministic across runs and thread counts") {
  pm::Rng rng(3);
  Mask mask({40, 30, 50}, scaling(0.7, 0.7, 5), 0);
  for (auto& v : mask.data) v = rng.uniform() < 0.3;
  const Mesh a = marching_cubes(mask);
  const Mesh b = marching_cubes(mask);
  Mesh c;
  {
    pm::ThreadLimit one(1);
    c = marching_cubes(mask);
  }
  Mesh d;
  {
    pm::ThreadLimit two(2);
    d = marching_cubes(mask);
  }
  CHECK(a.V == b.V);
  CHECK(a.F == b.F);
  CHECK(a.V == c.V);
  CHECK(a.F == c.F);
  CHECK(a.V == d.V);
  CHECK(a.F == d.F);
}

TEST_CASE("marching_cubes: empty volumes and bad input") {
  CHECK(marching_cubes(Mask({4, 4, 4}, Eigen::Matrix4d::Identity(), 0)).F.rows() == 0);
  CHECK(marching_cubes(Mask({0, 0, 0}, Eigen::Matrix4d::Identity())).V.rows() == 0);
  Mask bad({4, 4, 4}, Eigen::Matrix4d::Identity(), 1);
  bad.data.pop_back();
  CHECK_THROWS_AS(marching_cubes(bad), pm::InputError);
  Mask singular({2, 2, 2}, scaling(1, 0, 1), 1);
  CHECK_THROWS_AS(marching_cubes(singular), pm::InputError);
  ScalarField f({2, 2, 2}, Eigen::Matrix4d::Identity(), 0.0f);
  CHECK_THROWS_AS(marching_cubes(f, std::nanf("")), pm::InputError);
}
