// Placements of anatomy under a sagittal MRI grid: slice phase and tilt (recon/phantom/placement.h).
#include <doctest/doctest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "recon/phantom/placement.h"

using namespace pm;

namespace {

geo::Mesh ellipsoid() {
  geo::Mesh m = geo::icosphere(4);
  m.V.col(0) *= 20.0;  // left-right, across the 5 mm slices
  m.V.col(1) *= 30.0;
  m.V.col(2) *= 25.0;
  m.V.rowwise() += Eigen::RowVector3d(10, -40, 5);
  return m;
}

}  // namespace

TEST_CASE("placements: phase k / count, no tilt at 0, tilts up to the maximum from the seed") {
  const phantom::Placement p0 = phantom::placement(0, 8);
  CHECK(p0.slice_phase == 0.0);
  CHECK(p0.tilt_deg == 0.0);
  double largest = 0;
  for (int k = 1; k < 8; ++k) {
    const phantom::Placement p = phantom::placement(k, 8);
    CHECK(p.slice_phase == doctest::Approx(k / 8.0));
    CHECK(p.tilt_deg >= 0.0);
    CHECK(p.tilt_deg <= 10.0);
    CHECK(p.tilt_axis.norm() == doctest::Approx(1.0));
    largest = std::max(largest, p.tilt_deg);
    const phantom::Placement again = phantom::placement(k, 8);
    CHECK(again.tilt_axis == p.tilt_axis);  // deterministic
  }
  CHECK(largest > 3.0);  // the tilts are not all negligible
  CHECK(phantom::placement(3, 8, 10.0, 1).tilt_axis != phantom::placement(3, 8, 10.0, 0).tilt_axis);
  CHECK_THROWS_AS(phantom::placement(8, 8), InputError);
  CHECK_THROWS_AS(phantom::placement(-1, 8), InputError);
  CHECK_THROWS_AS(phantom::placement(1, 8, 50.0), InputError);
}

TEST_CASE("place: the truth is the mesh rotated about its box centre; the phase shifts the slices") {
  const geo::Mesh m = ellipsoid();
  const phantom::Placement tilted = phantom::placement(1, 8);
  const phantom::PlacedAnatomy a = phantom::place({&m}, {1}, tilted);
  REQUIRE(a.truth.size() == 1);
  const Eigen::RowVector3d centre = 0.5 * (m.V.colwise().minCoeff() + m.V.colwise().maxCoeff());
  const Eigen::Matrix3d R = Eigen::AngleAxisd(tilted.tilt_deg * M_PI / 180.0, tilted.tilt_axis).toRotationMatrix();
  for (Eigen::Index v = 0; v < m.V.rows(); v += 101)
    CHECK((a.truth[0].V.row(v) - ((m.V.row(v) - centre) * R.transpose() + centre)).norm() < 1e-9);
  CHECK(a.truth[0].F == m.F);
  // The grid stays axis-aligned (PIL), and the mask holds the organ's volume (partial volume).
  const Eigen::Matrix3d A = a.labels.voxel_to_world.topLeftCorner<3, 3>();
  CHECK(A(0, 2) == -5.0);
  CHECK(std::abs(A(1, 0)) > 0.69);
  std::int64_t inside = 0;
  for (std::int32_t l : a.labels.data) inside += l == 1;
  CHECK(inside * a.labels.voxel_volume() == doctest::Approx(geo::signed_volume(m)).epsilon(0.03));

  // Slice phase alone: the same grid shifted by phase x 5 mm along the slice axis.
  phantom::Placement half;
  half.slice_phase = 0.5;
  const phantom::PlacedAnatomy b = phantom::place({&m}, {1}, phantom::Placement{}), c = phantom::place({&m}, {1}, half);
  CHECK(b.labels.dims == c.labels.dims);
  const Eigen::Vector3d shift = c.labels.voxel_to_world.block<3, 1>(0, 3) - b.labels.voxel_to_world.block<3, 1>(0, 3);
  CHECK((shift - Eigen::Vector3d(-2.5, 0, 0)).norm() < 1e-4);
  CHECK(b.labels.data != c.labels.data);

  phantom::SagittalMriOptions bad;
  bad.slice_phase = 1.0;
  Rng rng(0);
  CHECK_THROWS_AS(phantom::sagittal_mri_grid({&m}, bad, rng), InputError);
}
