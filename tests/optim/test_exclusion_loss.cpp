#include <doctest/doctest.h>

#include <cmath>

#include "geometry/icosphere.h"
#include "optim/losses/exclusion_loss.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;

namespace {

// The signed distance (mm) to a sphere, sampled on an axis-aligned 0.5 mm grid over [-20, 20]^3.
geo::ScalarField sphere_field(const Eigen::Vector3d& centre, double radius) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity() * 0.5;
  A(3, 3) = 1;
  A.block<3, 1>(0, 3) = Eigen::Vector3d::Constant(-20);
  geo::ScalarField f({81, 81, 81}, A);
  for (int k = 0; k < 81; ++k)
    for (int j = 0; j < 81; ++j)
      for (int i = 0; i < 81; ++i) f.at(i, j, k) = static_cast<float>((f.world(i, j, k) - centre).norm() - radius);
  return f;
}

// Two balls of radius 8 mm whose centres are 15 mm apart along x: they overlap by 1 mm.
const geo::CanonicalFrame frame{Eigen::RowVector3d(-7.5, 0, 0), 1.0 / 8.0};  // of the own ball

optim::ExclusionFields overlapping_pair() {
  optim::ExclusionFields fields;
  fields.own = sphere_field({-7.5, 0, 0}, 8);
  fields.neighbours.push_back(sphere_field({7.5, 0, 0}, 8));
  fields.margin_mm = 0.2;
  return fields;
}

}  // namespace

TEST_CASE("exclusion term: zero away from the neighbour, positive where the organ crosses the mid-plane") {
  const optim::ExclusionFields fields = overlapping_pair();
  const geo::Mesh sphere = geo::icosphere(3);  // the unit sphere = the own ball in its canonical frame
  const ad::Matrix<double> V = sphere.V;
  ad::Matrix<double> g;
  const double value = optim::exclusion_term(V, fields, frame, &g);
  CHECK(value > 0);
  // Naive recomputation from the analytic distances: the mid-plane is x = 0 (both balls equal).
  double naive = 0;
  int violating = 0;
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const Eigen::Vector3d x = V.row(v).transpose() * 8.0 + Eigen::Vector3d(-7.5, 0, 0);
    const double phi_own = (x - Eigen::Vector3d(-7.5, 0, 0)).norm() - 8, phi_b = (x - Eigen::Vector3d(7.5, 0, 0)).norm() - 8;
    const double r = 0.2 / 8 - 0.5 * (phi_b - phi_own) / 8;
    if (r > 0) {
      naive += r * r;
      ++violating;
      CHECK(g(v, 0) > 0);  // descent moves it back (-x)
    } else {
      CHECK(g.row(v).norm() == 0);
    }
  }
  CHECK(violating > 0);
  CHECK(value == doctest::Approx(naive / static_cast<double>(V.rows())).epsilon(0.02));
  // No neighbours: nothing to keep out of.
  optim::ExclusionFields alone = fields;
  alone.neighbours.clear();
  CHECK(optim::exclusion_term(V, alone, frame, &g) == 0);
  CHECK(g.norm() == 0);
}

TEST_CASE("exclusion loss gradient") {
  const optim::ExclusionFields fields = overlapping_pair();
  Rng rng(11);
  // Points near the contact (canonical x in 0.8..1.05), so most terms are active.
  Md X = random_matrix(40, 3, rng, -0.3, 0.3);
  for (Eigen::Index i = 0; i < X.rows(); ++i) X(i, 0) = 0.8 + 0.25 * rng.uniform();
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::exclusion_loss(in[0], fields, frame); },
                 {X}, {.eps = 1e-7, .rtol = 1e-4, .atol = 1e-9});
  // The tape op and the kernel agree.
  ad::Tape<double> tape;
  ad::Parameter<double> p("v", X);
  const auto loss = optim::exclusion_loss(tape.leaf(p), fields, frame);
  CHECK(loss.item() == optim::exclusion_term<double>(X, fields, frame, nullptr));
}
