// One iteration of the paper's objective on the level-4 template (2562 vertices) against 5000
// target points with 5000 resampled mesh points (issue: the shared objective), and its parts.
// Compare with ../shared/peers/peer_torch_deform.py in the same run (bench/run_objective.sh).
#include <benchmark/benchmark.h>

#include "common/parallel.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "geometry/point_grid.h"
#include "geometry/sampling.h"
#include "optim/objective.h"
#include "optim/optimizer.h"

namespace {

using namespace pm;

struct Setup {
  geo::Mesh sphere = geo::icosphere(4);
  optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(sphere.V.rows()));
  std::unique_ptr<optim::Target> target;
  Setup() {
    // Target: an ellipsoid (the organ), 5000 points with normals.
    geo::Mesh ellipsoid = geo::icosphere(5);
    ellipsoid.V.col(0) *= 0.6;
    ellipsoid.V.col(2) *= 0.8;
    Rng rng(1);
    const auto samples = geo::sample_surface(ellipsoid.V, ellipsoid.F, 5000, rng);
    target = std::make_unique<optim::Target>(samples.points.cast<float>(),
                                             geo::sample_normals(ellipsoid.V, ellipsoid.F, samples).cast<float>());
  }
};

// Argument 0: threads; argument 1: 0 = cold start (unit sphere against the ellipsoid), 1 = near
// convergence (the template already on the ellipsoid, as in most of a fit's iterations).
void objective_iteration(benchmark::State& state) {
  ThreadLimit limit(static_cast<int>(state.range(0)));
  Setup s;
  geo::MatX3d start = s.sphere.V;
  if (state.range(1) == 1) {
    start.col(0) *= 0.6;
    start.col(2) *= 0.8;
  }
  ad::Parameter<float> V("v", start.cast<float>());
  optim::Adam<float> adam({&V}, {.lr = 0.01});
  ad::Tape<float> tape;
  Rng rng(2);
  optim::ObjectiveWorkspace workspace;
  for (auto _ : state) {
    tape.clear();
    const auto terms = optim::evaluate_objective(tape.leaf(V), s.structure, *s.target, {}, rng, workspace);
    V.zero_grad();
    tape.backward(terms.total);
    adam.step();
  }
}

// As the objective samples: the area table from float positions, then faces and weights only.
void sampling_5000(benchmark::State& state) {
  Setup s;
  const ad::Matrix<float> V = s.sphere.V.cast<float>();
  geo::AreaSampler sampler;
  Eigen::VectorXi face;
  ad::Matrix<float> bary;
  Rng rng(3);
  for (auto _ : state) {
    sampler.build_table(V, s.sphere.F);
    sampler.draw(5000, rng, face, bary);
    benchmark::DoNotOptimize(face.data());
  }
}

void nearest_neighbours(benchmark::State& state) {
  ThreadLimit limit(static_cast<int>(state.range(0)));
  Setup s;
  Rng rng(4);
  geo::MatX3d V = s.sphere.V;
  if (state.range(1) == 1) {
    V.col(0) *= 0.6;
    V.col(2) *= 0.8;
  }
  const geo::PointGrid<float>::Points P = geo::sample_surface(V, s.sphere.F, 5000, rng).points.cast<float>();
  const geo::PointGrid<float>::Points Q = s.target->points;
  std::vector<int> idx;
  std::vector<float> sq;
  for (auto _ : state) {
    s.target->grid.nearest_all(P, idx, sq);   // samples -> target
    geo::PointGrid<float> grid(P);            // rebuilt every step
    grid.nearest_all(Q, idx, sq);             // target -> samples
    s.target->grid.nearest_all(P.topRows(5120 < P.rows() ? 5120 : P.rows()), idx, sq);  // ~ face centroids
  }
}

// The tape part alone (forward + backward of every term, structure held fixed): surface points,
// chamfer, edge, Laplacian, normal, with the matches of the first iteration near convergence.
void losses_tape(benchmark::State& state) {
  Setup s;
  geo::MatX3d start = s.sphere.V;
  start.col(0) *= 0.6;
  start.col(2) *= 0.8;
  ad::Parameter<float> V("v", start.cast<float>());
  Rng rng(5);
  const geo::SurfaceSamples samples = geo::sample_surface(start, s.sphere.F, 5000, rng);
  const ad::Matrix<float> bary = samples.bary.cast<float>();
  std::vector<int> p_to_q, q_to_p, centroid_match;
  std::vector<float> sq;
  const geo::PointGrid<float>::Points P = samples.points.cast<float>();
  s.target->grid.nearest_all(P, p_to_q, sq);
  geo::PointGrid<float>(P).nearest_all(s.target->points, q_to_p, sq);
  const ad::Matrix<float> normals = geo::face_normals(geo::Mesh{start, s.sphere.F}).cast<float>();
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.clear();
    const ad::Tensor<float> X = tape.leaf(V);
    const ad::Tensor<float> Ps = optim::surface_points(X, s.structure, ad::as_span(samples.face), bary);
    ad::Tensor<float> total = optim::chamfer_loss(Ps, tape.constant(s.target->points), p_to_q, q_to_p);
    total = ad::add(total, optim::edge_loss(X, s.structure));
    total = ad::add(total, ad::mul(optim::laplacian_loss(X, s.structure), 0.1f));
    total = ad::add(total, ad::mul(optim::normal_loss(X, s.structure, normals), 0.01f));
    V.zero_grad();
    tape.backward(total);
  }
}

}  // namespace

BENCHMARK(objective_iteration)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(losses_tape)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(sampling_5000)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(nearest_neighbours)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMicrosecond)->UseRealTime();

BENCHMARK_MAIN();
