#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/inside.h"
#include "geometry/io/mesh_io.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;

namespace {


Mesh scaled(Mesh m, double s, const Eigen::RowVector3d& shift) {
  m.V = (m.V * s).rowwise() + shift;
  return m;
}

// Enclosed volume by the divergence theorem (outward orientation).
double mesh_volume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

int count_inside(const Mask& m) {
  int n = 0;
  for (auto x : m.data) n += x;
  return n;
}

Mesh real_mesh(const std::string& name) { return read_mesh(pm::test::shared_data("real/meshes/" + name)); }

// A grid affine covering the mesh's bounding box (padded by `pad` voxels) with `dims` voxels
// of the given spacing, optionally rotated about the box centre.
Eigen::Matrix4d grid_over(const Mesh& m, const Eigen::Vector3d& spacing, const Eigen::Matrix3d& R, std::array<int, 3>& dims) {
  const Eigen::Vector3d lo = m.V.colwise().minCoeff(), hi = m.V.colwise().maxCoeff();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double radius = 0.5 * (hi - lo).norm();
  for (int d = 0; d < 3; ++d) dims[d] = static_cast<int>(std::ceil(2 * radius / spacing(d))) + 2;
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = R * spacing.asDiagonal();
  const Eigen::Vector3d half(0.5 * (dims[0] - 1), 0.5 * (dims[1] - 1), 0.5 * (dims[2] - 1));
  A.block<3, 1>(0, 3) = centre - A.topLeftCorner<3, 3>() * half;
  return A;
}

// Voxel mask at `n` random voxels equals the winding-number test at their world centres.
void check_mask_against_winding(const Mesh& mesh, const Mask& mask, int n, std::uint64_t seed) {
  Rng rng(seed);
  MatX3d Q(n, 3);
  std::vector<std::array<int, 3>> ijk(static_cast<std::size_t>(n));
  for (int q = 0; q < n; ++q) {
    ijk[q] = {static_cast<int>(rng.below(mask.dims[0])), static_cast<int>(rng.below(mask.dims[1])), static_cast<int>(rng.below(mask.dims[2]))};
    Q.row(q) = mask.world(ijk[q][0], ijk[q][1], ijk[q][2]).transpose();
  }
  const Eigen::VectorXd w = winding_number(mesh.V, mesh.F, Q);
  int mismatches = 0, inside = 0;
  for (int q = 0; q < n; ++q) {
    const bool in = w(q) > 0.5;
    inside += in;
    if (in != (mask.at(ijk[q][0], ijk[q][1], ijk[q][2]) == 1)) ++mismatches;
  }
  CHECK(mismatches == 0);
  CHECK(inside >= 10);  // the sample reaches the interior
}

}  // namespace

TEST_CASE("winding number is 1 inside, 0 outside, sign follows orientation") {
  const Mesh m = scaled(icosphere(3), 2.0, {1, -1, 0.5});
  MatX3d Q(5, 3);
  Q << 1, -1, 0.5, 2, -0.5, 1, 1, -1, 2.4, 1, -1, 2.6, 40, 0, 0;
  const Eigen::VectorXd w = winding_number(m.V, m.F, Q);
  CHECK(w(0) == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(w(1) == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(w(2) == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(std::abs(w(3)) < 1e-9);
  CHECK(std::abs(w(4)) < 1e-9);
  Mesh flipped = m;
  flipped.F.col(1).swap(flipped.F.col(2));
  CHECK(winding_number(flipped.V, flipped.F, Q)(0) == doctest::Approx(-1.0).epsilon(1e-9));
  CHECK_THROWS_AS(winding_number(MatX3d(0, 3), MatX3i(0, 3), Q), InputError);
}

TEST_CASE("voxelised sphere volume matches the analytic volume") {
  const double r = 20.0;
  const Mesh m = scaled(icosphere(4), r, {0.3, -0.2, 0.1});
  std::array<int, 3> dims;
  const Eigen::Matrix4d A = grid_over(m, Eigen::Vector3d(1, 1, 1), Eigen::Matrix3d::Identity(), dims);
  const Mask mask = voxelize(m, dims, A);
  const double volume = count_inside(mask) * mask.voxel_volume();
  CHECK(volume == doctest::Approx(mesh_volume(m)).epsilon(0.01));
  CHECK(volume == doctest::Approx(4.0 / 3.0 * M_PI * r * r * r).epsilon(0.02));
  check_mask_against_winding(m, mask, 1000, 1);
}

TEST_CASE("rays through vertices, along edges and in face planes stay watertight") {
  // An octahedron |x|+|y|+|z| <= 5 and a cube [2, 8]^3 on the integer lattice: with the identity
  // affine, voxel centres hit vertices, edges and faces exactly. Every centre off the surface
  // must be labelled exactly; a parity error would corrupt whole rows.
  Mesh oct;
  oct.V.resize(6, 3);
  oct.V << 15, 10, 10, 5, 10, 10, 10, 15, 10, 10, 5, 10, 10, 10, 15, 10, 10, 5;
  oct.F.resize(8, 3);
  oct.F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  Mesh cube;
  cube.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) cube.V.row(i) << (i & 1 ? 8 : 2), (i & 2 ? 8 : 2), (i & 4 ? 8 : 2);
  cube.F.resize(12, 3);
  cube.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  REQUIRE(mesh_volume(cube) == doctest::Approx(216.0));
  const Mask mo = voxelize(oct, {21, 21, 21}, Eigen::Matrix4d::Identity());
  const Mask mc = voxelize(cube, {11, 11, 11}, Eigen::Matrix4d::Identity());
  int wrong = 0;
  for (int k = 0; k < 21; ++k)
    for (int j = 0; j < 21; ++j)
      for (int i = 0; i < 21; ++i) {
        const int l1 = std::abs(i - 10) + std::abs(j - 10) + std::abs(k - 10);
        if (l1 != 5) wrong += mo.at(i, j, k) != (l1 < 5 ? 1 : 0);
        if (i < 11 && j < 11 && k < 11) {
          const bool strictly_in = i > 2 && i < 8 && j > 2 && j < 8 && k > 2 && k < 8;
          const bool strictly_out = i < 2 || i > 8 || j < 2 || j > 8 || k < 2 || k > 8;
          if (strictly_in || strictly_out) wrong += mc.at(i, j, k) != (strictly_in ? 1 : 0);
        }
      }
  CHECK(wrong == 0);
}

TEST_CASE("scanline voxelisation equals the winding number on the real meshes, any affine" * pm::test::needs_shared_data()) {
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  for (const std::string name : {"hra_male_bladder.stl", "hra_female_uterus.stl", "hra_male_rectum.stl"}) {
    CAPTURE(name);
    const Mesh m = real_mesh(name);
    const Eigen::Vector3d extent = m.V.colwise().maxCoeff() - m.V.colwise().minCoeff();
    const double h = extent.maxCoeff() / 40.0;
    std::array<int, 3> dims;
    // Isotropic axis-aligned, then anisotropic (MRI-like 1 : 1 : 5) and rotated.
    const Mask iso = voxelize(m, dims, grid_over(m, Eigen::Vector3d(h, h, h), Eigen::Matrix3d::Identity(), dims));
    check_mask_against_winding(m, iso, 700, 2);
    std::array<int, 3> dims2;
    const Eigen::Matrix4d A2 = grid_over(m, Eigen::Vector3d(0.5 * h, 0.5 * h, 2.5 * h), rot, dims2);
    const Mask aniso = voxelize(m, dims2, A2);
    check_mask_against_winding(m, aniso, 700, 3);
    CHECK(count_inside(aniso) * aniso.voxel_volume() == doctest::Approx(mesh_volume(m)).epsilon(0.06));
  }
}

TEST_CASE("voxelised real bladder is about 73 mL" * pm::test::needs_shared_data()) {
  const Mesh m = real_mesh("hra_male_bladder.stl");
  std::array<int, 3> dims;
  const Mask mask = voxelize(m, dims, grid_over(m, Eigen::Vector3d(1, 1, 1), Eigen::Matrix3d::Identity(), dims));
  const double ml = count_inside(mask) * mask.voxel_volume() / 1000.0;
  CHECK(ml == doctest::Approx(73.0).epsilon(0.02));
  CHECK(ml == doctest::Approx(mesh_volume(m) / 1000.0).epsilon(0.01));
}

TEST_CASE("supersampled voxelisation labels by inside fraction >= 1/2") {
  const Mesh m = scaled(icosphere(2), 10.0, {0, 0, 0});
  std::array<int, 3> dims;
  const Eigen::Matrix4d A = grid_over(m, Eigen::Vector3d(2.5, 2.0, 3.0), Eigen::Matrix3d::Identity(), dims);
  const int s = 3, s3 = s * s * s, n = 800;
  const Mask mask = voxelize(m, dims, A, {s});
  // Reference: the winding number at the s^3 sub-voxel centres of random voxels.
  Rng rng(4);
  std::vector<std::array<int, 3>> ijk(n);
  MatX3d Q(n * s3, 3);
  auto off = [s](int a) { return (a + 0.5) / s - 0.5; };
  for (int v = 0; v < n; ++v) {
    ijk[v] = {static_cast<int>(rng.below(dims[0])), static_cast<int>(rng.below(dims[1])), static_cast<int>(rng.below(dims[2]))};
    for (int c = 0; c < s3; ++c)
      Q.row(v * s3 + c) = mask.world(ijk[v][0] + off(c % s), ijk[v][1] + off(c / s % s), ijk[v][2] + off(c / (s * s))).transpose();
  }
  const Eigen::VectorXd w = winding_number(m.V, m.F, Q);
  int wrong = 0, partial = 0;
  for (int v = 0; v < n; ++v) {
    int in = 0;
    for (int c = 0; c < s3; ++c) in += w(v * s3 + c) > 0.5;
    partial += in > 0 && in < s3;
    wrong += mask.at(ijk[v][0], ijk[v][1], ijk[v][2]) != (2 * in >= s3 ? 1 : 0);
  }
  CHECK(partial > 30);
  CHECK(wrong == 0);
  // s = 1 is the plain centre test.
  CHECK(voxelize(m, dims, A, {1}).data == voxelize(m, dims, A).data);
}

TEST_CASE("voxelize rejects bad arguments") {
  const Mesh m = icosphere(1);
  CHECK_THROWS_AS(voxelize(m, {0, 4, 4}, Eigen::Matrix4d::Identity()), InputError);
  Eigen::Matrix4d singular = Eigen::Matrix4d::Identity();
  singular(2, 2) = 0;
  CHECK_THROWS_AS(voxelize(m, {4, 4, 4}, singular), InputError);
  CHECK_THROWS_AS(voxelize(m, {4, 4, 4}, Eigen::Matrix4d::Identity(), {0}), InputError);
  CHECK_THROWS_AS(voxelize(Mesh{}, {4, 4, 4}, Eigen::Matrix4d::Identity()), InputError);
}

TEST_CASE("timing: 64^3 voxelisation of the 5120-face icosphere") {
  const Mesh m = scaled(icosphere(4), 1.0, {0, 0, 0});
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() *= 2.2 / 64;
  A.block<3, 1>(0, 3).setConstant(-1.1 + 1.1 / 64);
  double best = 1e30, best_s3 = 1e30;
  int inside = 0;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const Mask mask = voxelize(m, {64, 64, 64}, A);
    const auto t1 = std::chrono::steady_clock::now();
    const Mask mask3 = voxelize(m, {64, 64, 64}, A, {3});
    const auto t2 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
    best_s3 = std::min(best_s3, std::chrono::duration<double, std::milli>(t2 - t1).count());
    inside = count_inside(mask);
    CHECK(std::abs(count_inside(mask3) - inside) < inside / 50);
  }
  MESSAGE("voxelize 64^3, 5120 faces: " << best << " ms; supersample 3: " << best_s3 << " ms (min of 5)");
  CHECK(inside * std::pow(2.2 / 64, 3) == doctest::Approx(mesh_volume(m)).epsilon(0.03));
}
