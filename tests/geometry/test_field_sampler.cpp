#include <doctest/doctest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/field_sampler.h"

using namespace pm;
using geo::FieldSampler;
using geo::ScalarField;

namespace {

// An oblique, anisotropic grid (rotation, spacings 0.7 x 0.7 x 5 mm, offset) holding
// f(x) = <a, x> + b at its voxel centres.
ScalarField linear_field(const Eigen::Vector3d& a, double b) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  A.topLeftCorner<3, 3>() = R * Eigen::Vector3d(0.7, 0.7, 5.0).asDiagonal();
  A.block<3, 1>(0, 3) = Eigen::Vector3d(-10, 4, 2);
  ScalarField f({9, 7, 5}, A);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 9; ++i) f.at(i, j, k) = static_cast<float>(a.dot(f.world(i, j, k)) + b);
  return f;
}

}  // namespace

TEST_CASE("field sampler reproduces a linear field and its gradient inside the grid") {
  const Eigen::Vector3d a(0.25, -0.5, 0.125);
  const ScalarField f = linear_field(a, 1.5);
  const FieldSampler sampler(f);
  Rng rng(3);
  for (int n = 0; n < 200; ++n) {
    const Eigen::Vector3d u(0.05 + 7.9 * rng.uniform(), 0.05 + 5.9 * rng.uniform(), 0.05 + 3.9 * rng.uniform());
    const Eigen::Vector3d x = f.world(u[0], u[1], u[2]);
    Eigen::Vector3d g;
    const double v = sampler.value(x, &g);
    CHECK(v == doctest::Approx(a.dot(x) + 1.5).epsilon(1e-5));
    CHECK((g - a).norm() < 1e-5);
  }
  // At voxel centres the value is the stored one.
  CHECK(sampler.value(f.world(3, 2, 1)) == doctest::Approx(static_cast<double>(f.at(3, 2, 1))));
}

TEST_CASE("field sampler clamps outside the grid, with no gradient along the clamped axis") {
  const Eigen::Vector3d a(1.0, 0.0, 0.0);
  const ScalarField f = linear_field(a, 0.0);
  const FieldSampler sampler(f);
  // Beyond the last slice along k: the value of the border slice, and a gradient in the plane.
  const Eigen::Vector3d inside = f.world(4.3, 3.2, 4.0), outside = f.world(4.3, 3.2, 9.0);
  Eigen::Vector3d g_out;
  CHECK(sampler.value(outside, &g_out) == doctest::Approx(sampler.value(inside)));
  CHECK(std::abs(g_out.dot(f.voxel_to_world.block<3, 1>(0, 2))) < 1e-9);  // d/du_k = 0
}

TEST_CASE("field sampler refuses empty fields and singular affines") {
  ScalarField empty;
  CHECK_THROWS_AS(FieldSampler{empty}, InputError);
  ScalarField flat({2, 2, 2}, Eigen::Matrix4d::Identity());
  flat.voxel_to_world(2, 2) = 0;
  CHECK_THROWS_AS(FieldSampler{flat}, InputError);
  ScalarField wrong({2, 2, 2}, Eigen::Matrix4d::Identity());
  wrong.data.pop_back();
  CHECK_THROWS_AS(FieldSampler{wrong}, InputError);
}
