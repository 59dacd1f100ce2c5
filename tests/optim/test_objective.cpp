#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <memory>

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
