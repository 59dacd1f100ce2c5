#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include <Eigen/Geometry>



#include "common/error.h"
#include "geometry/metrics.h"
#include "geometry/point_grid.h"
#include "optim/losses/mesh_losses.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

namespace {

// A jittered octahedron: 6 vertices, 8 faces, CCW outward.
struct Octahedron {
  Md V;
  geo::MatX3i F;
  Octahedron() : V(6, 3), F(8, 3) {
    V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
    F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
    Rng rng(71);
    V += 0.1 * random_matrix(6, 3, rng);
  }
};

Eigen::RowVector3d face_normal(const Md& V, const geo::MatX3i& F, int f) {
  const Eigen::RowVector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  return (b - a).cross(c - a).normalized();
}

}  // namespace

TEST_CASE("mesh structure of an octahedron") {
  Octahedron o;
  const auto s = optim::MeshStructure::from_faces(o.F, 6);
  CHECK(s.edge_a.size() == 12);
  CHECK(s.ring_vertex.size() == 24);  // every vertex has 4 neighbours
  REQUIRE(s.ring_offset.size() == 7);
  for (int i = 0; i <= 6; ++i) CHECK(s.ring_offset[static_cast<std::size_t>(i)] == 4 * i);
  CHECK(s.face_pair_a.size() == 12);  // closed: every edge is interior
  CHECK_THROWS_AS(optim::MeshStructure::from_faces(o.F, 5), InputError);
}

TEST_CASE("each mesh loss equals its naive loop and is gradient-checked") {
  Octahedron o;
  const auto s = optim::MeshStructure::from_faces(o.F, 6);
  ad::Tape<double> tape;
  auto V = tape.constant(o.V);

  // Edge loss, naive.
  {
    std::set<std::pair<int, int>> edges;
    for (int f = 0; f < 8; ++f)
      for (int k = 0; k < 3; ++k) {
        int a = o.F(f, k), b = o.F(f, (k + 1) % 3);
        edges.insert({std::min(a, b), std::max(a, b)});
      }
    std::vector<double> len;
    for (auto [a, b] : edges) len.push_back((o.V.row(a) - o.V.row(b)).norm());
    double mean = 0, loss = 0;
    for (double l : len) mean += l / len.size();
    for (double l : len) loss += (l - mean) * (l - mean) / len.size();
    CHECK(optim::edge_loss(V, s).item() == doctest::Approx(loss).epsilon(1e-12));
  }
  // Laplacian loss, naive.
  {
    double loss = 0;
    for (int i = 0; i < 6; ++i) {
      std::set<int> ring;
      for (int f = 0; f < 8; ++f)
        for (int k = 0; k < 3; ++k)
          if (o.F(f, k) == i) ring.insert(o.F(f, (k + 1) % 3)), ring.insert(o.F(f, (k + 2) % 3));
      Eigen::RowVector3d m = Eigen::RowVector3d::Zero();
      for (int j : ring) m += o.V.row(j) / static_cast<double>(ring.size());
      loss += (o.V.row(i) - m).squaredNorm() / 6;
    }
    CHECK(optim::laplacian_loss(V, s).item() == doctest::Approx(loss).epsilon(1e-12));
  }
  // PyTorch3D's terms, naive: mean squared edge length, mean unsquared Laplacian.
  {
    std::set<std::pair<int, int>> edges;
    for (int f = 0; f < 8; ++f)
      for (int k = 0; k < 3; ++k) edges.insert({std::min(o.F(f, k), o.F(f, (k + 1) % 3)), std::max(o.F(f, k), o.F(f, (k + 1) % 3))});
    double length = 0;
    for (auto [a, b] : edges) length += (o.V.row(a) - o.V.row(b)).squaredNorm() / static_cast<double>(edges.size());
    CHECK(optim::edge_length_loss(V, s).item() == doctest::Approx(length).epsilon(1e-12));
    double norm = 0;
    for (int i = 0; i < 6; ++i) {
      std::set<int> ring;
      for (int f = 0; f < 8; ++f)
        for (int k = 0; k < 3; ++k)
          if (o.F(f, k) == i) ring.insert(o.F(f, (k + 1) % 3)), ring.insert(o.F(f, (k + 2) % 3));
      Eigen::RowVector3d m = Eigen::RowVector3d::Zero();
      for (int j : ring) m += o.V.row(j) / static_cast<double>(ring.size());
      norm += (o.V.row(i) - m).norm() / 6;
    }
    CHECK(optim::laplacian_norm_loss(V, s).item() == doctest::Approx(norm).epsilon(1e-12));
  }
  // Normal and normal-consistency losses, naive.
  Rng rng(72);
  Md target = random_matrix(8, 3, rng);
  target.rowwise().normalize();
  {
    double loss = 0;
    for (int f = 0; f < 8; ++f) loss += (1 - face_normal(o.V, o.F, f).dot(target.row(f))) / 8;
    CHECK(optim::normal_loss(V, s, target).item() == doctest::Approx(loss).epsilon(1e-12));
    double nc = 0;
    for (std::size_t k = 0; k < s.face_pair_a.size(); ++k)
      nc += (1 - face_normal(o.V, o.F, s.face_pair_a[k]).dot(face_normal(o.V, o.F, s.face_pair_b[k]))) / 12;
    CHECK(optim::normal_consistency_loss(V, s).item() == doctest::Approx(nc).epsilon(1e-12));
  }

  const GradCheckOptions loose{.eps = 1e-6, .rtol = 1e-5, .atol = 1e-8};
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::edge_loss(in[0], s); }, {o.V},
                 loose);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::laplacian_loss(in[0], s); },
                 {o.V}, loose);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::normal_loss(in[0], s, target); },
                 {o.V}, loose);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::edge_length_loss(in[0], s); },
                 {o.V}, loose);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::laplacian_norm_loss(in[0], s); },
                 {o.V}, loose);
  CHECK_GRADIENT(
      [&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::normal_consistency_loss(in[0], s); },
      {o.V}, loose);
}

TEST_CASE("surface points and chamfer: values against loops, gradients through the barycentric weights") {
  Octahedron o;
  const auto s = optim::MeshStructure::from_faces(o.F, 6);
  Rng rng(73);
  const std::vector<int> face = {0, 3, 3, 7, 5};
  Md bary = random_matrix(5, 3, rng, 0.1, 1.0);
  for (int i = 0; i < 5; ++i) bary.row(i) /= bary.row(i).sum();
  ad::Tape<double> tape;
  const Md P = optim::surface_points(tape.constant(o.V), s, face, bary).value();
  for (int i = 0; i < 5; ++i) {
    const Eigen::RowVector3d expected = bary(i, 0) * o.V.row(o.F(face[i], 0)) + bary(i, 1) * o.V.row(o.F(face[i], 1)) +
                                        bary(i, 2) * o.V.row(o.F(face[i], 2));
    CHECK((P.row(i) - expected).norm() < 1e-15);
  }
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::surface_points(in[0], s, face, bary); },
                 {o.V});

  const Md Q = random_matrix(4, 3, rng);
  const std::vector<int> p_to_q = {1, 0, 3, 3, 2}, q_to_p = {4, 4, 0, 1};
  double expected = 0;
  for (int i = 0; i < 5; ++i) expected += (P.row(i) - Q.row(p_to_q[i])).squaredNorm() / 5;
  for (int j = 0; j < 4; ++j) expected += (Q.row(j) - P.row(q_to_p[j])).squaredNorm() / 4;
  CHECK(optim::chamfer_loss(tape.constant(P), tape.constant(Q), p_to_q, q_to_p).item() ==
        doctest::Approx(expected).epsilon(1e-13));
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) {
    return optim::chamfer_loss(optim::surface_points(in[0], s, face, bary), in[1], p_to_q, q_to_p);
  }, {o.V, Q});
  CHECK_THROWS_AS(optim::chamfer_loss(tape.constant(Md(0, 3)), tape.constant(Q), {}, q_to_p), ad::ShapeError);

  // Another point set R in the second direction (a subset drawn from Q, as the objective does).
  const Md R = random_matrix(3, 3, rng);
  const std::vector<int> r_to_p = {2, 0, 4};
  double expected_r = 0;
  for (int i = 0; i < 5; ++i) expected_r += (P.row(i) - Q.row(p_to_q[i])).squaredNorm() / 5;
  for (int j = 0; j < 3; ++j) expected_r += (R.row(j) - P.row(r_to_p[j])).squaredNorm() / 3;
  CHECK(optim::chamfer_loss(tape.constant(P), tape.constant(Q), tape.constant(R), p_to_q, r_to_p).item() ==
        doctest::Approx(expected_r).epsilon(1e-13));
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) {
    return optim::chamfer_loss(optim::surface_points(in[0], s, face, bary), in[1], in[2], p_to_q, r_to_p);
  }, {o.V, Q, R});
  CHECK_THROWS_AS(optim::chamfer_loss(tape.constant(P), tape.constant(Q), tape.constant(R), p_to_q, q_to_p), ad::ShapeError);
}

TEST_CASE("the chamfer loss with exact nearest neighbours equals the CD metric on the same point sets") {
  Rng rng(74);
  const Md P = random_matrix(400, 3, rng), Q = random_matrix(300, 3, rng);
  std::vector<int> p_to_q, q_to_p;
  std::vector<double> squared;
  geo::PointGrid<double>(Q).nearest_all(P, p_to_q, squared);
  geo::PointGrid<double>(P).nearest_all(Q, q_to_p, squared);
  ad::Tape<double> tape;
  const double loss = optim::chamfer_loss(tape.constant(P), tape.constant(Q), p_to_q, q_to_p).item();
  CHECK(loss == doctest::Approx(geo::chamfer_distance(P, Q)).epsilon(1e-12));
}

TEST_CASE("fused losses: isolated vertices, open meshes, degenerate faces, constant targets, float") {
  Octahedron o;
  // A seventh vertex used by no face: its one-ring is empty, so its Laplacian residual is itself.
  Md V7(7, 3);
  V7 << o.V, Md::Constant(1, 3, 0.3);
  const auto s7 = optim::MeshStructure::from_faces(o.F, 7);
  ad::Tape<double> tape;
  {
    double loss = (V7.row(6)).squaredNorm() / 7;
    for (int i = 0; i < 6; ++i) {
      std::set<int> ring;
      for (int f = 0; f < 8; ++f)
        for (int k = 0; k < 3; ++k)
          if (o.F(f, k) == i) ring.insert(o.F(f, (k + 1) % 3)), ring.insert(o.F(f, (k + 2) % 3));
      Eigen::RowVector3d m = Eigen::RowVector3d::Zero();
      for (int j : ring) m += V7.row(j) / static_cast<double>(ring.size());
      loss += (V7.row(i) - m).squaredNorm() / 7;
    }
    CHECK(optim::laplacian_loss(tape.constant(V7), s7).item() == doctest::Approx(loss).epsilon(1e-12));
  }
  const GradCheckOptions loose{.eps = 1e-6, .rtol = 1e-5, .atol = 1e-8};
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::laplacian_loss(in[0], s7); },
                 {V7}, loose);

  // An open mesh (one face removed): fewer face pairs; a single triangle has none (loss 0).
  const geo::MatX3i open = o.F.topRows(7);
  const auto so = optim::MeshStructure::from_faces(open, 6);
  CHECK(so.face_pair_a.size() == 9);
  {
    double nc = 0;
    for (std::size_t k = 0; k < so.face_pair_a.size(); ++k)
      nc += (1 - face_normal(o.V, open, so.face_pair_a[k]).dot(face_normal(o.V, open, so.face_pair_b[k]))) / 9;
    CHECK(optim::normal_consistency_loss(tape.constant(o.V), so).item() == doctest::Approx(nc).epsilon(1e-12));
  }
  CHECK_GRADIENT(
      [&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::normal_consistency_loss(in[0], so); },
      {o.V}, loose);
  const auto single = optim::MeshStructure::from_faces(o.F.topRows(1), 6);
  CHECK(optim::normal_consistency_loss(tape.constant(o.V), single).item() == 0.0);

  // face_normals as its own node: unit rows equal to the loop, gradient-checked.
  const Md N = optim::face_normals(tape.constant(o.V), so).value();
  for (int f = 0; f < 7; ++f) CHECK((N.row(f) - face_normal(o.V, open, f)).norm() < 1e-14);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return optim::face_normals(in[0], so); },
                 {o.V}, loose);

  // A degenerate (zero-area) face: its normal is 0, the loss stays finite and so does its gradient.
  Md flat = o.V;
  flat.row(4) = 0.5 * (flat.row(0) + flat.row(2));  // face 0 = (0, 2, 4) collapses to a segment
  Rng rng(75);
  Md target = random_matrix(8, 3, rng);
  target.rowwise().normalize();
  {
    double loss = 1.0 / 8;  // face 0 contributes 1 - 0
    for (int f = 1; f < 8; ++f) loss += (1 - face_normal(flat, o.F, f).dot(target.row(f))) / 8;
    const auto n = optim::normal_loss(tape.constant(flat), optim::MeshStructure::from_faces(o.F, 6), target);
    CHECK(n.item() == doctest::Approx(loss).epsilon(1e-4));  // the collapsed face's cross is ~1e-17, not 0
    ad::Parameter<double> P("v", flat);
    ad::Tape<double> t2;
    const auto s = optim::MeshStructure::from_faces(o.F, 6);
    t2.backward(optim::normal_loss(t2.leaf(P), s, target));
    CHECK(P.grad.allFinite());
  }
  // Edge loss with a zero-length edge (the kink of |e|): finite value and gradient.
  {
    Md pinched = o.V;
    pinched.row(4) = pinched.row(0);
    ad::Parameter<double> P("v", pinched);
    ad::Tape<double> t2;
    const auto s = optim::MeshStructure::from_faces(o.F, 6);
    const auto e = optim::edge_loss(t2.leaf(P), s);
    CHECK(std::isfinite(e.item()));
    t2.backward(e);
    CHECK(P.grad.allFinite());
  }

  // Chamfer against a constant target (only P gets a gradient), and with P matched to itself.
  const std::vector<int> face = {0, 3, 3, 7, 5};
  Md bary = random_matrix(5, 3, rng, 0.1, 1.0);
  for (int i = 0; i < 5; ++i) bary.row(i) /= bary.row(i).sum();
  const Md Q = random_matrix(4, 3, rng);
  const std::vector<int> p_to_q = {1, 0, 3, 3, 2}, q_to_p = {4, 4, 0, 1};
  const auto s = optim::MeshStructure::from_faces(o.F, 6);
  CHECK_GRADIENT([&](ad::Tape<double>& t, const std::vector<TensorD>& in) {
    return optim::chamfer_loss(optim::surface_points(in[0], s, face, bary), t.constant(Q), p_to_q, q_to_p);
  }, {o.V});
  const std::vector<int> shift = {1, 2, 3, 4, 0};
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) {
    const TensorD P = optim::surface_points(in[0], s, face, bary);
    return optim::chamfer_loss(P, P, shift, shift);
  }, {o.V});
  CHECK_THROWS_AS(optim::chamfer_loss(tape.constant(Md(5, 3)), tape.constant(Q), std::vector<int>{9, 0, 0, 0, 0}, q_to_p),
                  ad::ShapeError);
  CHECK_THROWS_AS(optim::surface_points(tape.constant(o.V), s, std::vector<int>{0, 1, 2, 3, 8}, bary), ad::ShapeError);
  CHECK_THROWS_AS(optim::edge_loss(tape.constant(V7), s), ad::ShapeError);

  // The float instantiation computes the same values (to float precision).
  ad::Tape<float> tf;
  const ad::Matrix<float> Vf = o.V.cast<float>();
  auto Tf = tf.constant(Vf);
  auto Td = tape.constant(o.V);
  CHECK(optim::edge_loss(Tf, s).item() == doctest::Approx(optim::edge_loss(Td, s).item()).epsilon(1e-5));
  CHECK(optim::laplacian_loss(Tf, s).item() == doctest::Approx(optim::laplacian_loss(Td, s).item()).epsilon(1e-5));
  CHECK(optim::normal_loss(Tf, s, ad::Matrix<float>(target.cast<float>())).item() ==
        doctest::Approx(optim::normal_loss(Td, s, target).item()).epsilon(1e-5));
  CHECK(optim::normal_consistency_loss(Tf, s).item() ==
        doctest::Approx(optim::normal_consistency_loss(Td, s).item()).epsilon(1e-4));
}

TEST_CASE("the scalar terms off the tape, recorded with record_term, are the tape ops bit for bit") {
  Octahedron o;
  const auto s = optim::MeshStructure::from_faces(o.F, 6);
  Rng rng(77);
  Md target = random_matrix(8, 3, rng);
  target.rowwise().normalize();
  // Each term two ways: the tape op, and its kernel off the tape, then put on the tape.
  auto both = [&](const char* op, auto tape_op, auto kernel) {
    CAPTURE(op);
    ad::Parameter<double> A("a", o.V), B("b", o.V);
    ad::Tape<double> ta, tb;
    const TensorD la = tape_op(ta.leaf(A));
    ta.backward(ad::mul(la, 0.7));
    Md gradient;
    const double value = kernel(o.V, &gradient);
    CHECK(kernel(o.V, nullptr) == value);  // the value does not depend on the gradient request
    const TensorD lb = optim::record_term(op, tb.leaf(B), value, gradient);
    tb.backward(ad::mul(lb, 0.7));
    CHECK(la.item() == lb.item());
    CHECK(A.grad == B.grad);
    CHECK(A.grad.norm() > 0);
  };
  both("edge_loss", [&](const TensorD& V) { return optim::edge_loss(V, s); },
       [&](const Md& V, Md* g) { return optim::edge_term(V, s, g); });
  both("laplacian_loss", [&](const TensorD& V) { return optim::laplacian_loss(V, s); },
       [&](const Md& V, Md* g) { return optim::laplacian_term(V, s, g); });
  both("edge_length_loss", [&](const TensorD& V) { return optim::edge_length_loss(V, s); },
       [&](const Md& V, Md* g) { return optim::edge_length_term(V, s, g); });
  both("laplacian_norm_loss", [&](const TensorD& V) { return optim::laplacian_norm_loss(V, s); },
       [&](const Md& V, Md* g) { return optim::laplacian_norm_term(V, s, g); });
  both("normal_loss", [&](const TensorD& V) { return optim::normal_loss(V, s, target); },
       [&](const Md& V, Md* g) { return optim::normal_term(V, s, target, g); });
  both("normal_consistency_loss", [&](const TensorD& V) { return optim::normal_consistency_loss(V, s); },
       [&](const Md& V, Md* g) { return optim::normal_consistency_term(V, s, g); });
  // Wrong shapes: positions of another mesh, a gradient of the wrong size.
  Md gradient;
  CHECK_THROWS_AS(optim::edge_term(Md(Md::Zero(5, 3)), s, &gradient), ad::ShapeError);
  ad::Parameter<double> P("p", o.V);
  ad::Tape<double> t;
  Md wrong = Md::Zero(5, 3);
  CHECK_THROWS_AS(optim::record_term("edge_loss", t.leaf(P), 0.0, wrong), ad::ShapeError);
}
