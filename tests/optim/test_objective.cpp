#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <set>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/icosphere.h"
#include "geometry/sampling.h"
#include "optim/objective.h"

using namespace pm;

namespace {

// The level-3 template against an ellipsoid target, as in a fit.
struct Case {
  geo::Mesh sphere = geo::icosphere(3);
  optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(sphere.V.rows()));
  std::unique_ptr<optim::Target> target;
  Case() {
    geo::Mesh ellipsoid = geo::icosphere(4);
    ellipsoid.V.col(0) *= 0.6;
    ellipsoid.V.col(2) *= 0.8;
    Rng rng(11);
    const auto samples = geo::sample_surface(ellipsoid.V, ellipsoid.F, 3000, rng);
    target = std::make_unique<optim::Target>(samples.points.cast<float>(),
                                             geo::sample_normals(ellipsoid.V, ellipsoid.F, samples).cast<float>());
  }
};

struct Evaluation {
  std::vector<float> terms;  // total, chamfer, edge, laplacian, normal, normal consistency
  ad::Matrix<float> grad;
};

// One evaluation from `start`; with `workspace`, through it (else a fresh one).
Evaluation evaluate(const Case& c, const geo::MatX3d& start, int threads, std::uint64_t seed,
                    optim::ObjectiveWorkspace* workspace = nullptr) {
  ThreadLimit limit(threads);
  ad::Parameter<float> V("v", start.cast<float>());
  ad::Tape<float> tape;
  Rng rng(seed);
  optim::ObjectiveOptions options;
  options.weights.normal_consistency = 0.5;
  const optim::ObjectiveTerms t = workspace ? optim::evaluate_objective(tape.leaf(V), c.structure, *c.target, options, rng, *workspace)
                                            : optim::evaluate_objective(tape.leaf(V), c.structure, *c.target, options, rng);
  tape.backward(t.total);
  return {{t.total.item(), t.chamfer.item(), t.edge.item(), t.laplacian.item(), t.normal.item(),
           t.normal_consistency.item()},
          V.grad};
}

bool same_bytes(const Evaluation& a, const Evaluation& b) {
  return a.terms.size() == b.terms.size() && a.grad.size() == b.grad.size() &&
         std::memcmp(a.terms.data(), b.terms.data(), a.terms.size() * sizeof(float)) == 0 &&
         std::memcmp(a.grad.data(), b.grad.data(), static_cast<std::size_t>(a.grad.size()) * sizeof(float)) == 0;
}

}  // namespace

TEST_CASE("objective: same seed, same bytes, with 1 or 2 threads (cold start and near convergence)") {
  const Case c;
  geo::MatX3d near = c.sphere.V;
  near.col(0) *= 0.6;
  near.col(2) *= 0.8;
  for (const geo::MatX3d* start : std::vector<const geo::MatX3d*>{&c.sphere.V, &near}) {
    const Evaluation one = evaluate(c, *start, 1, 5), two = evaluate(c, *start, 2, 5), again = evaluate(c, *start, 2, 5);
    CHECK(same_bytes(one, two));
    CHECK(same_bytes(two, again));
    CHECK(!same_bytes(one, evaluate(c, *start, 1, 6)));  // the seed does change the samples
    for (float v : one.terms) CHECK(std::isfinite(v));
  }
}

TEST_CASE("objective: a reused workspace gives the bytes of a fresh one") {
  const Case c;
  geo::MatX3d near = c.sphere.V;
  near.col(0) *= 0.6;
  near.col(2) *= 0.8;
  optim::ObjectiveWorkspace workspace;
  // Alternate shapes and seeds through one workspace: its buffers then hold the other shape's
  // samples, grid and matches when each evaluation starts.
  for (int round = 0; round < 2; ++round)
    for (const geo::MatX3d* start : std::vector<const geo::MatX3d*>{&c.sphere.V, &near}) {
      const std::uint64_t seed = 7 + static_cast<std::uint64_t>(round);
      CHECK(same_bytes(evaluate(c, *start, 2, seed, &workspace), evaluate(c, *start, 1, seed)));
    }
}

TEST_CASE("objective: the terms drop from the cold start to the fitted shape; bad input") {
  const Case c;
  geo::MatX3d near = c.sphere.V;
  near.col(0) *= 0.6;
  near.col(2) *= 0.8;
  const Evaluation cold = evaluate(c, c.sphere.V, 1, 5), fitted = evaluate(c, near, 1, 5);
  CHECK(fitted.terms[1] < 0.5f * cold.terms[1]);  // chamfer
  CHECK(fitted.terms[4] < cold.terms[4]);         // normal
  ad::Tape<float> tape;
  Rng rng(1);
  ad::Parameter<float> wrong("v", ad::Matrix<float>::Zero(5, 3));
  CHECK_THROWS_AS(optim::evaluate_objective(tape.leaf(wrong), c.structure, *c.target, {}, rng), ad::ShapeError);
  optim::ObjectiveOptions none;
  none.weights = {0, 0, 0, 0, 0};
  ad::Parameter<float> V("v", c.sphere.V.cast<float>());
  CHECK_THROWS_AS(optim::evaluate_objective(tape.leaf(V), c.structure, *c.target, none, rng), InputError);
  CHECK_THROWS_AS(optim::Target(ad::Matrix<float>(0, 3), ad::Matrix<float>(0, 3)), InputError);
}

namespace {

// The objective recomputed naively in double, straight from its definition (../shared/METHOD.md
// §4): brute-force nearest neighbours, edges and one-rings from F with std::set.
struct NaiveTerms {
  double chamfer = 0, edge = 0, laplacian = 0, normal = 0, consistency = 0, edge_length = 0, laplacian_norm = 0;
};

int nearest(const geo::MatX3d& Q, const Eigen::RowVector3d& x) {
  int best = 0;
  for (Eigen::Index q = 1; q < Q.rows(); ++q)
    if ((Q.row(q) - x).squaredNorm() < (Q.row(best) - x).squaredNorm()) best = static_cast<int>(q);
  return best;
}

Eigen::RowVector3d unit_normal(const geo::MatX3d& V, const geo::MatX3i& F, Eigen::Index f) {
  const Eigen::RowVector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  return (b - a).cross(c - a).normalized();
}

NaiveTerms naive_terms(const geo::MatX3d& V, const geo::MatX3i& F, const geo::MatX3d& Q, const geo::MatX3d& N) {
  NaiveTerms t;
  // Chamfer with the vertices as the mesh's points (ObjectiveOptions::mesh_samples = 0).
  for (Eigen::Index p = 0; p < V.rows(); ++p) t.chamfer += (Q.row(nearest(Q, V.row(p))) - V.row(p)).squaredNorm() / V.rows();
  for (Eigen::Index q = 0; q < Q.rows(); ++q) t.chamfer += (V.row(nearest(V, Q.row(q))) - Q.row(q)).squaredNorm() / Q.rows();
  std::map<std::pair<int, int>, std::vector<Eigen::Index>> edge_faces;
  std::vector<std::set<int>> ring(static_cast<std::size_t>(V.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(f);
      ring[static_cast<std::size_t>(a)].insert(b);
      ring[static_cast<std::size_t>(b)].insert(a);
    }
  double mean_length = 0;
  for (const auto& [e, faces] : edge_faces) mean_length += (V.row(e.first) - V.row(e.second)).norm() / edge_faces.size();
  for (const auto& [e, faces] : edge_faces) {
    t.edge += std::pow((V.row(e.first) - V.row(e.second)).norm() - mean_length, 2) / edge_faces.size();
    t.edge_length += (V.row(e.first) - V.row(e.second)).squaredNorm() / edge_faces.size();
    REQUIRE(faces.size() == 2);  // closed mesh: every edge interior
    t.consistency += (1 - unit_normal(V, F, faces[0]).dot(unit_normal(V, F, faces[1]))) / edge_faces.size();
  }
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
    for (int j : ring[static_cast<std::size_t>(i)]) mean += V.row(j) / ring[static_cast<std::size_t>(i)].size();
    t.laplacian += (V.row(i) - mean).squaredNorm() / V.rows();
    t.laplacian_norm += (V.row(i) - mean).norm() / V.rows();
  }
  // Normal: each face's normal against that of the target point nearest to its centroid.
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d centroid = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))) / 3.0;
    t.normal += (1 - unit_normal(V, F, f).dot(N.row(nearest(Q, centroid)))) / F.rows();
  }
  return t;
}

}  // namespace

TEST_CASE("objective: each term and the total equal a naive recomputation (weights x terms; each face centroid's target normal)") {
  const geo::Mesh sphere = geo::icosphere(3);
  const optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(sphere.V.rows()));
  Rng rng(21);
  // A lumpy ellipsoid (every term non-zero), against target points on a larger ellipsoid whose
  // normals are random unit vectors: a face that picked any other target point than the one
  // nearest to its centroid would change the normal term visibly.
  geo::MatX3d V = sphere.V;
  V.col(0) *= 0.7;
  for (Eigen::Index i = 0; i < V.rows(); ++i) V.row(i) *= 1.0 + 0.05 * rng.uniform(-1, 1);
  geo::Mesh ellipsoid = geo::icosphere(4);
  ellipsoid.V.col(0) *= 0.6;
  ellipsoid.V.col(2) *= 0.9;
  const geo::MatX3d Q = geo::sample_surface(ellipsoid.V, ellipsoid.F, 1500, rng).points;
  geo::MatX3d N(Q.rows(), 3);
  for (Eigen::Index q = 0; q < Q.rows(); ++q)
    N.row(q) = Eigen::RowVector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
  const optim::Target target(Q.cast<float>(), N.cast<float>());
  // What the float computation sees: the positions rounded to float.
  const geo::MatX3d Vf = V.cast<float>().cast<double>(), Qf = Q.cast<float>().cast<double>(),
                    Nf = N.cast<float>().cast<double>();
  const NaiveTerms naive = naive_terms(Vf, sphere.F, Qf, Nf);

  optim::ObjectiveOptions options;
  options.mesh_samples = 0;  // the vertices are the mesh's points: no sampling to reproduce
  options.weights = {.chamfer = 1.3, .edge = 0.7, .laplacian = 2.0, .normal = 0.05, .normal_consistency = 0.3,
                     .edge_length = 0.4, .laplacian_norm = 0.6};
  ad::Parameter<float> P("v", V.cast<float>());
  ad::Tape<float> tape;
  Rng unused(1);
  const optim::ObjectiveTerms t = optim::evaluate_objective(tape.leaf(P), structure, target, options, unused);
  CHECK(t.chamfer.item() == doctest::Approx(naive.chamfer).epsilon(1e-5));
  CHECK(t.edge.item() == doctest::Approx(naive.edge).epsilon(1e-4));
  CHECK(t.laplacian.item() == doctest::Approx(naive.laplacian).epsilon(1e-5));
  CHECK(t.normal.item() == doctest::Approx(naive.normal).epsilon(1e-5));
  CHECK(t.normal_consistency.item() == doctest::Approx(naive.consistency).epsilon(1e-4));
  CHECK(t.edge_length.item() == doctest::Approx(naive.edge_length).epsilon(1e-5));
  CHECK(t.laplacian_norm.item() == doctest::Approx(naive.laplacian_norm).epsilon(1e-5));
  CHECK_FALSE(t.exclusion.valid());  // no exclusion fields in the target
  const optim::ObjectiveWeights& w = options.weights;
  const double weighted = w.chamfer * t.chamfer.item() + w.edge * t.edge.item() + w.laplacian * t.laplacian.item() +
                          w.normal * t.normal.item() + w.normal_consistency * t.normal_consistency.item() +
                          w.edge_length * t.edge_length.item() + w.laplacian_norm * t.laplacian_norm.item();
  CHECK(t.total.item() == doctest::Approx(weighted).epsilon(1e-6));
  CHECK(t.total.item() == doctest::Approx(w.chamfer * naive.chamfer + w.edge * naive.edge + w.laplacian * naive.laplacian +
                                          w.normal * naive.normal + w.normal_consistency * naive.consistency +
                                          w.edge_length * naive.edge_length + w.laplacian_norm * naive.laplacian_norm)
                              .epsilon(1e-5));
  // A term with weight 0 is left out of the total (and not computed).
  options.weights.normal_consistency = 0;
  ad::Tape<float> tape2;
  const optim::ObjectiveTerms without = optim::evaluate_objective(tape2.leaf(P), structure, target, options, unused);
  CHECK_FALSE(without.normal_consistency.valid());
  CHECK(without.total.item() == doctest::Approx(t.total.item() - 0.3 * t.normal_consistency.item()).epsilon(1e-6));
}

TEST_CASE("objective: vertices that are not tape leaves (a network's output) give the leaf's terms and gradients") {
  const Case c;
  geo::MatX3d near = c.sphere.V;
  near.col(0) *= 0.6;
  near.col(2) *= 0.8;
  optim::ObjectiveOptions options;
  options.weights.normal_consistency = 0.5;
  options.weights.edge_length = 0.3;
  options.weights.laplacian_norm = 0.2;
  auto run = [&](bool leaf) {
    ad::Parameter<float> P("p", near.cast<float>());
    ad::Tape<float> tape;
    Rng rng(9);
    // Stage 2: V = f(weights); here V = P * 1 + 0, two ops on the tape above the leaf.
    const ad::Tensor<float> V = leaf ? tape.leaf(P) : ad::add(ad::mul(tape.leaf(P), 1.0f), 0.0f);
    const optim::ObjectiveTerms t = optim::evaluate_objective(V, c.structure, *c.target, options, rng);
    tape.backward(t.total);
    return Evaluation{{t.total.item(), t.chamfer.item(), t.edge.item(), t.laplacian.item(), t.normal.item(),
                       t.normal_consistency.item(), t.edge_length.item(), t.laplacian_norm.item()},
                      P.grad};
  };
  const Evaluation leaf = run(true), inner = run(false);
  CHECK(same_bytes(leaf, inner));
  CHECK(leaf.grad.norm() > 0);
}

TEST_CASE("objective: a dense target's second chamfer direction is a fresh draw; deterministic, unbiased") {
  const Case c;
  geo::MatX3d near = c.sphere.V;
  near.col(0) *= 0.6;
  near.col(2) *= 0.8;
  auto chamfer = [&](int target_samples, int threads, std::uint64_t seed) {
    ThreadLimit limit(threads);
    ad::Parameter<float> V("v", near.cast<float>());
    ad::Tape<float> tape;
    Rng rng(seed);
    optim::ObjectiveOptions options;
    options.target_samples = target_samples;
    const optim::ObjectiveTerms t = optim::evaluate_objective(tape.leaf(V), c.structure, *c.target, options, rng);
    tape.backward(t.total);
    return std::pair<float, ad::Matrix<float>>(t.chamfer.item(), V.grad);
  };
  // 3000 target points: 5000 draws would be more than all of them, so all are used.
  CHECK(chamfer(5000, 1, 3).first == chamfer(0, 1, 3).first);
  // 500 of 3000: the same bits with 1 or 2 threads, another draw with another seed, and over many
  // seeds the mean of the estimates is the full chamfer (the mesh samples are drawn alike).
  CHECK(chamfer(500, 1, 4).first == chamfer(500, 2, 4).first);
  CHECK(chamfer(500, 1, 4).second == chamfer(500, 2, 4).second);
  double drawn = 0, full = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    drawn += chamfer(500, 1, seed).first / 40.0;
    full += chamfer(0, 1, seed).first / 40.0;
  }
  CHECK(drawn == doctest::Approx(full).epsilon(0.05));
  CHECK(chamfer(500, 1, 4).first != chamfer(0, 1, 4).first);
}
