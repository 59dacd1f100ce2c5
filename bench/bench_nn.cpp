// Network benchmarks (issue 7). Argument: thread count (2 = the target machine).
//   edge_conv_*     one EdgeConv layer, N = 2048 points, k = 16, 32 -> 32 channels, forward +
//                   backward: textbook edge matmul vs the linear identity (gather + add) vs the
//                   identity with the maximum moved before the activation (the layer's path)
//   train_step/B    one training step of the default model (nn::ModelConfig{}), icosphere
//                   4/3/2, 2048 points per cloud, batch of B clouds: forward, the stage-1 loss
//                   (optim::displacement_loss against a fixed pseudo-label), backward, and the
//                   Adam step over every parameter; the batch structure (k-NN, cells) is
//                   prepared once, outside the timing, as a training loop caches it. Stage 2
//                   adds the objective on each predicted mesh (bench_objective)
//   prepare_batch   that structure step for one 2048-point cloud
// Counters: ms_per_sample (printed with an "s" suffix by Google Benchmark: read it as ms),
// params, peak_rss_mb (getrusage ru_maxrss of the process so far: run one benchmark per process,
// e.g. --benchmark_filter='train_step/2/8/0/100/2/', for the peak of one configuration).
// CPU time is the process's (both threads).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "autodiff/data_parallel.h"

#include "common/parallel.h"
#include "common/rng.h"
#include "nn/layers/edge_conv.h"
#include "nn/graph/graph_ops.h"
#include "nn/model/model.h"
#include "optim/losses/displacement_loss.h"
#include "optim/optimizer.h"

namespace ad = pm::ad;
namespace nn = pm::nn;
using M = ad::Matrix<float>;

namespace {

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

void add_cloud(nn::Batch& b, int n, const Eigen::RowVector3d& axes, int organ, pm::Rng& rng) {
  const int begin = static_cast<int>(b.points.rows());
  b.points.conservativeResize(begin + n, 3);
  b.normals.conservativeResize(begin + n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::RowVector3d d(rng.normal(), rng.normal(), rng.normal());
    d.normalize();
    b.points.row(begin + i) = d.cwiseProduct(axes);
    b.normals.row(begin + i) = d.cwiseQuotient(axes).normalized();
  }
  if (b.cloud_offsets.empty()) b.cloud_offsets.push_back(0);
  b.cloud_offsets.push_back(begin + n);
  b.organ.push_back(organ);
}

nn::Batch make_batch(int clouds, int points, pm::Rng& rng) {
  nn::Batch b;
  for (int s = 0; s < clouds; ++s) add_cloud(b, points, {1.0, 0.5 + 0.05 * s, 0.4 + 0.03 * s}, s % 4, rng);
  return b;
}

struct EdgeFixture {
  nn::Graph g;
  ad::Parameter<float> x, w, b;
  EdgeFixture() {
    pm::Rng rng(1);
    nn::Batch batch = make_batch(1, 2048, rng);
    g = nn::knn_graph(batch.points, batch.cloud_offsets, 16);
    M xv(2048, 32), wv(64, 32);
    for (int i = 0; i < xv.size(); ++i) xv.data()[i] = static_cast<float>(rng.uniform(-1, 1));
    for (int i = 0; i < wv.size(); ++i) wv.data()[i] = static_cast<float>(rng.uniform(-0.2, 0.2));
    x = ad::Parameter<float>("x", xv);
    w = ad::Parameter<float>("w", wv);
    b = ad::Parameter<float>("b", M::Zero(1, 32));
  }
};

enum class EdgePath { reference, gather_add, fused_max };

void edge_conv(benchmark::State& state, EdgePath path) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  EdgeFixture f;
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.clear();
    const auto x = tape.leaf(f.x), w = tape.leaf(f.w), b = tape.leaf(f.b);
    ad::Tensor<float> y;
    if (path == EdgePath::reference) {
      y = nn::edge_conv_reference(x, f.g, w, b, nn::Activation::leaky_relu);
    } else {
      const auto wb = ad::slice_rows(w, 32, 32);
      const auto both = ad::matmul(x, ad::concat_cols<float>({ad::slice_rows(w, 0, 32) - wb, wb}));
      const auto a = ad::slice_cols(both, 0, 32) + b, c = ad::slice_cols(both, 32, 32);
      if (path == EdgePath::gather_add)
        y = ad::segment_max(ad::leaky_relu(ad::gather_rows(a, f.g.target) + ad::gather_rows(c, f.g.source), 0.2f),
                            f.g.target, f.g.num_nodes);
      else
        y = ad::leaky_relu(a + nn::neighbor_max(c, f.g), 0.2f);
    }
    tape.backward(ad::sum(y));
    benchmark::DoNotOptimize(f.w.grad.data());
  }
  state.counters["ms"] = benchmark::Counter(static_cast<double>(state.iterations()) / 1e3,
                                            benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void edge_conv_reference(benchmark::State& s) { edge_conv(s, EdgePath::reference); }
void edge_conv_gather_add(benchmark::State& s) { edge_conv(s, EdgePath::gather_add); }
void edge_conv_fused_max(benchmark::State& s) { edge_conv(s, EdgePath::fused_max); }

const nn::TemplateHierarchy& default_template() {
  static const nn::TemplateHierarchy h = nn::icosphere_template();
  return h;
}

// Args: threads, batch size, conv kind (0 geo, 1 pointwise), width scale (percent of default),
// batching (0: one pass over the concatenated batch, 1: one pass per sample on the same tape,
// gradients accumulated in the parameters; the samples do not interact, so the gradient is the
// same; 2: as 1, but the samples spread over the free threads' tapes by ad::DataParallel, leaf
// gradients kept on the tapes and added into the parameters in sample order).
void train_step(benchmark::State& state) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  const int B = static_cast<int>(state.range(1));
  nn::ModelConfig config;
  config.conv = state.range(2) == 0 ? nn::VertexConv::geo : nn::VertexConv::pointwise;
  if (const int pct = static_cast<int>(state.range(3)); pct != 100) {
    auto scale = [&](int w) { return std::max(2, (w * pct / 100) / 2 * 2); };  // even, for 2 heads
    config.point_width = scale(config.point_width);
    config.template_width = scale(config.template_width);
    for (int& w : config.unet_widths) w = scale(w);
  }
  nn::Model<float> model(config, default_template());
  pm::Rng rng(7);
  const bool per_sample = state.range(4) >= 1, two_tapes = state.range(4) == 2;
  std::vector<nn::Batch> batches;
  if (per_sample)
    for (int b = 0; b < B; ++b) batches.push_back(make_batch(1, 2048, rng));
  else
    batches.push_back(make_batch(B, 2048, rng));
  std::vector<nn::BatchStructure> structures;
  for (const auto& b : batches) structures.push_back(nn::prepare_batch(b, config.k, config.cells_per_axis));
  const int rows_per_pass = (per_sample ? 1 : B) * model.template_vertices();
  M target(rows_per_pass, 3);  // a pseudo-label: displacements of the size of a fit's
  for (Eigen::Index i = 0; i < target.size(); ++i) target.data()[i] = static_cast<float>(rng.uniform(-0.3, 0.3));
  pm::optim::Adam<float> adam(model.parameters(), {.lr = 1e-3});
  ad::Tape<float> tape;
  ad::DataParallel<float> parallel(model.parameters());
  const float weight = 1.0f / static_cast<float>(batches.size());
  auto loss = [&](ad::Tape<float>& t, int b) {
    const auto out = model.forward(t, batches[static_cast<std::size_t>(b)], structures[static_cast<std::size_t>(b)]);
    return pm::optim::displacement_loss(out, t.constant(target)) * weight;
  };
  auto gradients = [&] {
    for (auto* p : model.parameters()) p->zero_grad();
    if (!two_tapes) {
      for (std::size_t b = 0; b < batches.size(); ++b) {
        tape.clear();
        tape.backward(loss(tape, static_cast<int>(b)));
      }
      return;
    }
    parallel.accumulate(static_cast<int>(batches.size()), loss);
  };
  auto step = [&] {
    gradients();
    adam.step();
  };
  step();  // warm-up: the first pass allocates the tape's buffers, later passes reuse them
  for (auto _ : state) {
    step();
    benchmark::DoNotOptimize(model.parameters().front()->grad.data());
  }
  state.counters["ms_per_sample"] = benchmark::Counter(static_cast<double>(state.iterations()) * B / 1e3,
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["params"] = static_cast<double>(model.parameter_count());
  state.counters["peak_rss_mb"] = peak_rss_mb();
  state.counters["tapes"] = static_cast<double>(two_tapes ? parallel.tapes() : 1);
  state.counters["cells_per_cloud"] = static_cast<double>(structures[0].num_cells) / (per_sample ? 1 : B);
}

void prepare_batch(benchmark::State& state) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  pm::Rng rng(8);
  const nn::Batch batch = make_batch(1, 2048, rng);
  for (auto _ : state) benchmark::DoNotOptimize(nn::prepare_batch(batch, 16, 8).num_cells);
}

}  // namespace

BENCHMARK(edge_conv_reference)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->MinTime(2.0);
BENCHMARK(edge_conv_gather_add)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->MinTime(2.0);
BENCHMARK(edge_conv_fused_max)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->MinTime(2.0);
BENCHMARK(train_step)
    ->Args({2, 1, 0, 100, 0})->Args({2, 8, 0, 100, 0})->Args({2, 8, 0, 100, 1})->Args({2, 8, 0, 100, 2})->Args({2, 8, 1, 100, 2})
    ->Args({2, 8, 0, 25, 2})->Args({2, 8, 0, 50, 2})->Args({2, 8, 0, 75, 2})->Args({1, 1, 0, 100, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->MinTime(3.0);
BENCHMARK(prepare_batch)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
