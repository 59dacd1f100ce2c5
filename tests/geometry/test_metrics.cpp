#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "common/error.h"
#include "geometry/canonical.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "geometry/metrics.h"
#include "geometry/self_intersection.h"
#include "geometry/topology.h"

using namespace pm;
using namespace pm::geo;

namespace {

Mesh scaled(Mesh m, double s, Eigen::RowVector3d shift = Eigen::RowVector3d::Zero()) {
  m.V = (m.V * s).rowwise() + shift;
  return m;
}

double naive_chamfer(const MatX3d& P, const MatX3d& Q) {
  auto one_way = [](const MatX3d& A, const MatX3d& B) {
    double total = 0;
    for (int i = 0; i < A.rows(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (int j = 0; j < B.rows(); ++j) best = std::min(best, (A.row(i) - B.row(j)).squaredNorm());
      total += best;
    }
    return total / A.rows();
  };
  return one_way(P, Q) + one_way(Q, P);
}

}  // namespace

TEST_CASE("chamfer distance: naive loop, a mesh against itself, a translated copy") {
  Rng rng(81);
  MatX3d P(300, 3), Q(200, 3);
  for (int i = 0; i < P.size(); ++i) P.data()[i] = rng.uniform(-1, 1);
  for (int i = 0; i < Q.size(); ++i) Q.data()[i] = rng.uniform(-1, 1);
  CHECK(chamfer_distance(P, Q) == doctest::Approx(naive_chamfer(P, Q)).epsilon(1e-12));
  CHECK(chamfer_distance(P, P) == 0.0);
  const Mesh sphere = icosphere(4);
  Rng r1(5);
  // Independent samples on each side: only sampling noise remains (spacing ~0.08 on a unit sphere).
  const double self = chamfer_distance(sphere, sphere, 2000, r1);
  CHECK(self > 0.0);
  CHECK(self < 5e-3);
  // A translation by t far larger than the sample spacing: CD ~ 2 t^2 for a large shift.
  Rng r3(6);
  CHECK(chamfer_distance(sphere, scaled(sphere, 1.0, {10, 0, 0}), 2000, r3) == doctest::Approx(2 * 81.0).epsilon(0.05));
  CHECK_THROWS_AS(chamfer_distance(MatX3d(0, 3), Q), InputError);
}

TEST_CASE("surface distances: concentric spheres are |r1 - r2| apart") {
  const Mesh a = icosphere(5);
  const Mesh b = scaled(a, 1.1);
  Rng rng(82);
  const SurfaceDistances d = surface_distances(a, b, 4000, rng);
  // Flat facets sit inside the unit sphere by up to ~1e-3 at level 5.
  CHECK(d.mean_symmetric == doctest::Approx(0.1).epsilon(0.02));
  CHECK(d.hd95 == doctest::Approx(0.1).epsilon(0.03));
  CHECK(d.max >= d.hd95);
  Rng rng2(83);
  CHECK(surface_distances(a, a, 2000, rng2).max < 1e-12);
}

TEST_CASE("DSC on the 64^3 grid and against a mask; volume error") {
  const Mesh a = icosphere(4);
  CHECK(dice_on_grid(a, a) == 1.0);
  // Radii 1 and 0.9: DSC = 2 * 0.729 / 1.729 analytically (grid error ~1%).
  CHECK(dice_on_grid(a, scaled(a, 0.9)) == doctest::Approx(2 * 0.729 / 1.729).epsilon(0.02));
  CHECK(dice_on_grid(a, scaled(a, 1.0, {5, 0, 0})) == 0.0);
  CHECK(volume_error(scaled(a, 2.0), a) == doctest::Approx(7.0).epsilon(1e-12));
  Mask m({3, 3, 3}, Eigen::Matrix4d::Identity());
  Mask n = m;
  m.at(1, 1, 1) = 1;
  CHECK(dice(m, n) == 0.0);
  n.at(1, 1, 1) = 1;
  n.at(0, 0, 0) = 1;
  CHECK(dice(m, n) == doctest::Approx(2.0 / 3.0));
  CHECK(dice(Mask({2, 2, 2}, Eigen::Matrix4d::Identity()), Mask({2, 2, 2}, Eigen::Matrix4d::Identity())) == 1.0);
  CHECK_THROWS_AS(dice(m, Mask({2, 2, 2}, Eigen::Matrix4d::Identity())), InputError);
}

TEST_CASE("NC, LS, ELC and triangle quality against naive definitions") {
  const Mesh a = icosphere(3);
  // NC of a sphere: every dihedral angle is small, NC > 0 and shrinks with level.
  CHECK(normal_consistency(a) > 0);
  CHECK(normal_consistency(icosphere(4)) < normal_consistency(a));
  // ELC: mean squared edge length over undirected edges.
  const MatX2i E = unique_edges(a.F);
  double elc = 0;
  for (int e = 0; e < E.rows(); ++e) elc += (a.V.row(E(e, 0)) - a.V.row(E(e, 1))).squaredNorm() / E.rows();
  CHECK(edge_length_consistency(a) == doctest::Approx(elc).epsilon(1e-12));
  CHECK(edge_length_consistency(scaled(a, 2.0)) == doctest::Approx(4 * elc).epsilon(1e-12));
  // LS: zero for an unchanged or translated mesh, scales with the square for a scaling.
  CHECK(laplacian_smoothing(a.V, a.V, a.F) == 0.0);
  CHECK(laplacian_smoothing(a.V, scaled(a, 1.0, {1, 2, 3}).V, a.F) < 1e-25);
  const double ls2 = laplacian_smoothing(a.V, scaled(a, 2.0).V, a.F);
  CHECK(ls2 > 0);
  CHECK(laplacian_smoothing(a.V, scaled(a, 3.0).V, a.F) == doctest::Approx(4 * ls2).epsilon(1e-9));
  // Triangle quality: an equilateral triangle has 60 degrees.
  Mesh tri;
  tri.V.resize(3, 3);
  tri.V << 0, 0, 0, 1, 0, 0, 0.5, std::sqrt(3.0) / 2, 0;
  tri.F.resize(1, 3);
  tri.F << 0, 1, 2;
  CHECK(triangle_quality(tri).min_angle_deg == doctest::Approx(60.0));
  tri.V(2, 1) = 0.05;
  const TriangleQuality q = triangle_quality(tri);
  CHECK(q.min_angle_deg < 10);
  CHECK(q.below_10_deg == 1);
  CHECK(q.below_20_deg == 1);
  CHECK(triangle_quality(a).min_angle_deg > 50);
}

TEST_CASE("normalised scores and the weighted overall score (eq. 14-15)") {
  std::vector<MetricRow> rows = {{.cd = 1.0, .dsc = 0.9, .nc = 0.1, .elc = 2.0, .ls = 0.5},
                                 {.cd = 2.0, .dsc = 0.6, .nc = 0.05, .elc = 1.0, .ls = 1.0}};
  const auto s = normalized_scores(rows);
  CHECK(s[0].cd == 100);
  CHECK(s[1].cd == 50);
  CHECK(s[1].dsc == doctest::Approx(100 * 0.6 / 0.9));
  CHECK(s[0].nc == 50);
  CHECK(s[0].overall == doctest::Approx(0.35 * 100 + 0.35 * 100 + 0.1 * (50 + 50 + 100)));
  CHECK(s[1].overall == doctest::Approx(0.35 * 50 + 0.35 * 100 * 0.6 / 0.9 + 0.1 * (100 + 100 + 50)));
}

TEST_CASE("canonical frame: unit radius about the vertex centroid, exact inverse within rounding") {
  const Mesh a = scaled(icosphere(2), 37.0, {10, -20, 5});
  const CanonicalFrame f = CanonicalFrame::of(a.V);
  const MatX3d c = f.to_canonical(a.V);
  CHECK(c.rowwise().norm().maxCoeff() == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(c.colwise().mean().norm() < 1e-14);
  CHECK((f.to_world(c) - a.V).cwiseAbs().maxCoeff() < 1e-12);
  CHECK_THROWS_AS(CanonicalFrame::of(MatX3d::Zero(3, 3)), InputError);
}

TEST_CASE("percentage of self-intersecting faces: none on a sphere, a naive pair loop on two crossing spheres") {
  CHECK(self_intersecting_face_percent(icosphere(3)) == 0);
  CHECK(self_intersecting_face_percent(Mesh{}) == 0);
  // Two unit spheres 1.2 apart in one mesh: the faces near their intersection circle cross.
  const Mesh a = icosphere(2), b = scaled(icosphere(2), 1.0, {1.2, 0, 0});
  Mesh both;
  both.V.resize(a.V.rows() + b.V.rows(), 3);
  both.V << a.V, b.V;
  both.F.resize(a.F.rows() + b.F.rows(), 3);
  both.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  std::vector<char> hit(static_cast<std::size_t>(both.F.rows()), 0);
  for (int f = 0; f < both.F.rows(); ++f)
    for (int g = f + 1; g < both.F.rows(); ++g)
      if (faces_intersect(both, f, g)) hit[static_cast<std::size_t>(f)] = hit[static_cast<std::size_t>(g)] = 1;
  int count = 0;
  for (char h : hit) count += h;
  REQUIRE(count > 0);
  CHECK(self_intersecting_face_percent(both) == doctest::Approx(100.0 * count / both.F.rows()));
  CHECK(self_intersecting_face_percent(both) < 50);
}
