// One iteration of the paper's objective on the level-4 template (2562 vertices) against 5000
// target points with 5000 resampled mesh points (issue: the shared objective), and its parts:
// forward, backward and the Adam step at a fixed state (cold start, near convergence), the mean
// step of a fit from the sphere (what the peer times), the sampling, the nearest-neighbour work
// and the tape ops of the loss terms.
// Compare with ../shared/peers/peer_torch_deform.py in the same run (bench/run_objective.sh).
#include <benchmark/benchmark.h>

#include "common/parallel.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "geometry/point_grid.h"
#include "geometry/sampling.h"
#include "optim/objective.h"
#include "optim/optimizer.h"
#include "recon/fit.h"

namespace {

using namespace pm;

struct Setup {
  geo::Mesh sphere = geo::icosphere(4);
  optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(sphere.V.rows()));
  std::unique_ptr<optim::Target> target;
  explicit Setup(int target_points = 5000) {
    // Target: an ellipsoid (the organ), 5000 points with normals (the fit's default: 20000).
    geo::Mesh ellipsoid = geo::icosphere(5);
    ellipsoid.V.col(0) *= 0.6;
    ellipsoid.V.col(2) *= 0.8;
    Rng rng(1);
    const auto samples = geo::sample_surface(ellipsoid.V, ellipsoid.F, target_points, rng);
    target = std::make_unique<optim::Target>(samples.points.cast<float>(),
                                             geo::sample_normals(ellipsoid.V, ellipsoid.F, samples).cast<float>());
  }
};

// Argument 0: threads; argument 1: 0 = cold start (the unit sphere against the ellipsoid: the
// first iteration of a fit), 1 = near convergence (the template already on the ellipsoid, as in
// most of a fit's iterations). Every timed iteration starts from those positions (they are put
// back after the Adam step, a 30 KB copy), so the state named is the state measured: the
// positions decide the nearest-neighbour work, and stepping on would turn the cold start into a
// converging fit.
void iteration(benchmark::State& state, int target_points, const optim::ObjectiveOptions& options) {
  ThreadLimit limit(static_cast<int>(state.range(0)));
  Setup s(target_points);
  geo::MatX3d start = s.sphere.V;
  if (state.range(1) == 1) {
    start.col(0) *= 0.6;
    start.col(2) *= 0.8;
  }
  const ad::Matrix<float> start_f = start.cast<float>();
  ad::Parameter<float> V("v", start_f);
  optim::Adam<float> adam({&V}, {.lr = 0.01});
  ad::Tape<float> tape;
  Rng rng(2);
  optim::ObjectiveWorkspace workspace;
  for (auto _ : state) {
    tape.clear();
    const auto terms = optim::evaluate_objective(tape.leaf(V), s.structure, *s.target, options, rng, workspace);
    V.zero_grad();
    tape.backward(terms.total);
    adam.step();
    V.value = start_f;
  }
}

// The paper's objective against 5000 target points.
void objective_iteration(benchmark::State& state) { iteration(state, 5000, {}); }
// The fit's default objective (recon/fit.h) against its target points (20000).
void fit_objective_iteration(benchmark::State& state) {
  iteration(state, recon::FitOptions{}.target_points, recon::default_fit_objective());
}

// A fit from the unit sphere, as the PyTorch peer times its loop: each benchmark iteration runs
// kFitSteps Adam steps from the sphere (positions, moments and sample stream start afresh);
// the counter ms_per_step is the mean over those steps (printed with an "s" suffix: read ms).
constexpr int kFitSteps = 200;
void fit_from_sphere(benchmark::State& state) {
  ThreadLimit limit(static_cast<int>(state.range(0)));
  Setup s;
  const ad::Matrix<float> start = s.sphere.V.cast<float>();
  ad::Tape<float> tape;
  optim::ObjectiveWorkspace workspace;
  for (auto _ : state) {
    ad::Parameter<float> V("v", start);
    optim::Adam<float> adam({&V}, {.lr = 0.01});
    Rng rng(2);
    for (int k = 0; k < kFitSteps; ++k) {
      tape.clear();
      const auto terms = optim::evaluate_objective(tape.leaf(V), s.structure, *s.target, {}, rng, workspace);
      V.zero_grad();
      tape.backward(terms.total);
      adam.step();
    }
  }
  state.counters["ms_per_step"] = benchmark::Counter(static_cast<double>(state.iterations()) * kFitSteps / 1e3,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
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

// The nearest-neighbour work of one objective evaluation, as optim/objective.cpp does it: the
// target points nearest to the 5000 mesh samples and to the 5120 face centroids (one batch, for
// the chamfer and normal terms), then a grid over the samples (rebuilt every step) and the
// samples nearest to the 5000 target points. Arguments as objective_iteration.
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
  const geo::MatX3i& F = s.sphere.F;
  geo::PointGrid<float>::Points queries(P.rows() + F.rows(), 3);
  queries.topRows(P.rows()) = P;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    queries.row(P.rows() + f) = ((V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))) / 3.0).cast<float>();
  const geo::PointGrid<float>::Points& Q = s.target->points;
  std::vector<int> idx;
  std::vector<float> sq;
  geo::PointGrid<float> grid;
  for (auto _ : state) {
    s.target->grid.nearest_all(queries, idx, sq);  // samples and face centroids -> target
    grid.build(P);                                 // the grid over the samples, rebuilt every step
    grid.nearest_all(Q, idx, sq);                  // target -> samples
    benchmark::DoNotOptimize(idx.data());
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
BENCHMARK(fit_objective_iteration)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(fit_from_sphere)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(losses_tape)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(sampling_5000)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(nearest_neighbours)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMicrosecond)->UseRealTime();

BENCHMARK_MAIN();
