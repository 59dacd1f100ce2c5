#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/file_io.h"
#include "common/rng.h"
#include "geometry/distance_transform.h"
#include "geometry/marching_cubes.h"
#include "geometry/slice_interpolation.h"
#include "tests/support/shared_data.h"

using namespace pm::geo;

namespace {

constexpr double kPi = 3.14159265358979323846;

Mask random_mask(pm::Rng& rng, std::array<int, 3> dims, const Eigen::Matrix4d& A, double fill) {
  Mask m(dims, A, 0);
  for (auto& v : m.data) v = rng.uniform() < fill;
  return m;
}

// Brute force: nearest centre satisfying `want` (in 3-D, or within the slice orthogonal to axis).
double brute_distance(const Mask& m, int i, int j, int k, bool want, int slice_axis) {
  double best = std::numeric_limits<double>::infinity();
  const int p[3] = {i, j, k};
  for (int c = 0; c < m.dims[2]; ++c)
    for (int b = 0; b < m.dims[1]; ++b)
      for (int a = 0; a < m.dims[0]; ++a) {
        const int q[3] = {a, b, c};
        if (slice_axis >= 0 && q[slice_axis] != p[slice_axis]) continue;
        if ((m.at(a, b, c) != 0) != want) continue;
        best = std::min(best, (m.world(a, b, c) - m.world(i, j, k)).norm());
      }
  return best;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

Eigen::Matrix4d sagittal_affine() {
  // Sagittal slices along voxel axis 0 (5 mm), 0.7 mm in-plane, rotated and shifted.
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 0, 1)).toRotationMatrix() *
                            Eigen::Vector3d(5.0, 0.7, 0.7).asDiagonal();
  A.block<3, 1>(0, 3) = Eigen::Vector3d(-20, -15, 4);
  return A;
}

// Closed and consistently oriented: every directed edge once, and its reverse once.
bool closed_oriented(const Mesh& m) {
  std::vector<std::pair<int, int>> d;
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) d.push_back({m.F(f, k), m.F(f, (k + 1) % 3)});
  std::sort(d.begin(), d.end());
  if (std::adjacent_find(d.begin(), d.end()) != d.end()) return false;
  for (auto [a, b] : d)
    if (!std::binary_search(d.begin(), d.end(), std::make_pair(b, a))) return false;
  return true;
}

// Minimal private NIfTI-1 reader for the test data: uint8 data, sform affine (the project's
// reader lives elsewhere).
Mask read_uint8_sform_nifti(const std::string& path) {
  const pm::Bytes raw = pm::gunzip(pm::read_file(path), path);
  REQUIRE(raw.size() >= 352);
  auto i16 = [&](std::size_t at) { std::int16_t v; std::memcpy(&v, raw.data() + at, 2); return v; };
  auto f32 = [&](std::size_t at) { float v; std::memcpy(&v, raw.data() + at, 4); return v; };
  REQUIRE(i16(70) == 2);    // DT_UINT8
  REQUIRE(i16(254) > 0);    // sform_code
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) A(r, c) = f32(280 + 16 * r + 4 * c);
  Mask m({i16(42), i16(44), i16(46)}, A, 0);
  const std::size_t offset = std::max<std::size_t>(352, static_cast<std::size_t>(f32(108)));
  REQUIRE(raw.size() >= offset + m.size());
  std::copy(raw.begin() + offset, raw.begin() + offset + m.size(), m.data.begin());
  return m;
}

}  // namespace

TEST_CASE("distance_transform: matches brute force on random anisotropic masks") {
  pm::Rng rng(5);
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix() *
                            Eigen::Vector3d(0.7, 1.3, 5.0).asDiagonal();
  for (int trial = 0; trial < 20; ++trial) {
    const Mask m = random_mask(rng, {7, 6, 5}, A, trial < 10 ? 0.1 : 0.6);
    for (int slice_axis : {-1, 0, 2}) {
      const ScalarField d = distance_transform(m, {slice_axis});
      const ScalarField s = signed_distance(m, {slice_axis});
      for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 6; ++j)
          for (int i = 0; i < 7; ++i) {
            const double to_in = brute_distance(m, i, j, k, true, slice_axis);
            const double to_out = brute_distance(m, i, j, k, false, slice_axis);
            if (std::isinf(to_in)) {
              REQUIRE(std::isinf(d.at(i, j, k)));
            } else {
              REQUIRE(d.at(i, j, k) == doctest::Approx(to_in).epsilon(1e-5));
            }
            const double expect = m.at(i, j, k) ? -to_out : to_in;
            if (std::isinf(expect)) {
              REQUIRE(s.at(i, j, k) == static_cast<float>(expect));
            } else {
              REQUIRE(s.at(i, j, k) == doctest::Approx(expect).epsilon(1e-5));
            }
          }
    }
  }
}

TEST_CASE("distance_transform: empty mask is infinite, bad options throw") {
  const Mask empty({4, 3, 2}, Eigen::Matrix4d::Identity(), 0);
  const ScalarField d = distance_transform(empty);
  CHECK(std::all_of(d.data.begin(), d.data.end(), [](float v) { return std::isinf(v) && v > 0; }));
  CHECK_THROWS_AS(distance_transform(empty, {3}), pm::InputError);
  Mask bad = empty;
  bad.data.resize(5);
  CHECK_THROWS_AS(signed_distance(bad), pm::InputError);
}

TEST_CASE("interpolate_slices: a sphere from 5 mm slices beats plain marching cubes") {
  const double r = 22.0;
  const Eigen::Matrix4d A = sagittal_affine();
  Mask mask({14, 90, 90}, A, 0);
  const Eigen::Vector3d c = mask.world(6.3, 44.2, 45.1);
  for (int k = 0; k < 90; ++k)
    for (int j = 0; j < 90; ++j)
      for (int i = 0; i < 14; ++i) mask.at(i, j, k) = (mask.world(i, j, k) - c).norm() < r;

  const ScalarField field = interpolate_slices(mask);
  CHECK(field.dims[0] == 15 * 7 + 1);  // auto axis 0, factor round(5 / 0.7) = 7
  CHECK(field.dims[1] == 90);
  CHECK(field.dims[2] == 90);
  for (int k = 0; k < 14; ++k) {
    const Eigen::Vector3d old_pos = mask.world(k, 3, 7);
    const Eigen::Vector3d new_pos = field.world((k + 1) * 7, 3, 7);
    CHECK((old_pos - new_pos).norm() < 1e-9);
  }

  auto mean_error = [&](const Mesh& m) {
    double sum = 0;
    for (int v = 0; v < m.V.rows(); ++v) sum += std::abs((m.V.row(v).transpose() - c).norm() - r);
    return sum / static_cast<double>(m.V.rows());
  };
  const Mesh smooth = marching_cubes(field, 0.0f);
  const Mesh plain = marching_cubes(mask);
  const double e_smooth = mean_error(smooth), e_plain = mean_error(plain);
  MESSAGE("mean |d| interpolated " << e_smooth << " mm, plain MC " << e_plain << " mm");
  CHECK(e_smooth < 0.6 * e_plain);
  const double vol = 4.0 / 3.0 * kPi * r * r * r;
  CHECK(signed_volume(smooth) == doctest::Approx(vol).epsilon(0.04));
}

TEST_CASE("interpolate_slices: options, caps and failure modes") {
  Mask mask({5, 6, 4}, Eigen::Matrix4d::Identity(), 0);
  mask.at(2, 2, 1) = mask.at(2, 3, 1) = mask.at(2, 2, 2) = 1;
  const ScalarField f = interpolate_slices(mask, {2, 4, 0.0});
  CHECK(f.dims[2] == 5 * 4 + 1);
  // Old slice 1 sits at new index 8 and keeps the per-slice signed distance.
  const ScalarField s = signed_distance(mask, {2});
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 5; ++i) CHECK(f.at(i, j, 8) == doctest::Approx(s.at(i, j, 1)));
  // Caps: the surface closes halfway between the last organ slice and the next.
  const Mesh m = marching_cubes(f, 0.0f);
  double zmin = 1e9, zmax = -1e9;
  for (int v = 0; v < m.V.rows(); ++v) {
    zmin = std::min(zmin, m.V(v, 2));
    zmax = std::max(zmax, m.V(v, 2));
  }
  CHECK(zmin == doctest::Approx(0.5).epsilon(0.01));
  CHECK(zmax == doctest::Approx(2.5).epsilon(0.01));
  // Empty mask: no surface.
  CHECK(marching_cubes(interpolate_slices(Mask({3, 3, 3}, Eigen::Matrix4d::Identity(), 0)), 0.0f).F.rows() == 0);
  CHECK_THROWS_AS(interpolate_slices(mask, {3, 0, 0.0}), pm::InputError);
  CHECK_THROWS_AS(interpolate_slices(mask, {-1, -2, 0.0}), pm::InputError);
  CHECK_THROWS_AS(interpolate_slices(mask, {-1, 0, -1.0}), pm::InputError);
  CHECK_THROWS_AS(interpolate_slices(Mask()), pm::InputError);
}

TEST_CASE("interpolate_slices: real prostate mask (4 mm slices) gives a closed surface of the right volume" * pm::test::needs_shared_data()) {
  const Mask mask = read_uint8_sform_nifti(pm::test::shared_data("real/masks/msd_prostate_mri_whole.nii.gz"));
  const double voxels = std::count_if(mask.data.begin(), mask.data.end(), [](std::uint8_t v) { return v != 0; }) *
                        mask.voxel_volume();
  CHECK(voxels == doctest::Approx(47298.3).epsilon(0.001));  // nibabel: 47.30 mL
  const Mesh plain = marching_cubes(mask);
  CHECK(closed_oriented(plain));
  CHECK(signed_volume(plain) > 0.9 * voxels);
  CHECK(signed_volume(plain) < voxels);
  const ScalarField field = interpolate_slices(mask);  // axis 2 (4 mm), factor round(4 / 0.6) = 7
  CHECK(field.dims[2] == 16 * 7 + 1);
  const Mesh smooth = marching_cubes(field, 0.0f);
  CHECK(closed_oriented(smooth));
  CHECK(signed_volume(smooth) == doctest::Approx(voxels).epsilon(0.1));
  MESSAGE("prostate: voxels " << voxels << " mm3, plain MC " << signed_volume(plain) << ", interpolated "
                              << signed_volume(smooth) << " (" << smooth.F.rows() << " faces)");
}

TEST_CASE("interpolate_slices: the output's voxel count is checked against max_voxels before any work") {
  // 6 x 5 pixels on 4 slices, factor 3: (4 + 1) * 3 + 1 = 16 output slices of 30 voxels = 480.
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.diagonal() << 1.0, 1.0, 3.0, 1.0;
  Mask m({6, 5, 4}, A, 0);
  m.at(2, 2, 1) = m.at(3, 2, 2) = 1;
  SliceInterpolationOptions o;
  o.factor = 3;
  o.max_voxels = 480;
  const ScalarField f = interpolate_slices(m, o);
  CHECK(f.data.size() == 480);
  o.max_voxels = 479;
  try {
    interpolate_slices(m, o);
    FAIL("no LimitError");
  } catch (const pm::LimitError& e) {
    CHECK(e.limit() == "max-voxels");
    CHECK(std::string(e.what()).find("480 voxels") != std::string::npos);
  }
  // 0.01 mm pixels on 50 mm slices ask for 5000 new slices per gap: 100 x 100 pixels would make
  // 2.5e8 voxels (1 GB of floats), refused at once by the default limit.
  A.diagonal() << 0.01, 0.01, 50.0, 1.0;
  Mask thin({100, 100, 4}, A, 0);
  thin.at(2, 2, 1) = 1;
  CHECK_THROWS_AS(interpolate_slices(thin, {}), pm::LimitError);
}
