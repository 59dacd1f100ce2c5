// Engine benchmarks (issue: foundation), run side by side with bench/torch_autodiff.py by
// bench/run_autodiff.sh. The argument of each benchmark is the thread count.
//   tape_overhead: ns per recorded op (4 x 4 adds), forward only and forward + backward
//   mlp_step:      3-layer 256-wide MLP, batch 4096, forward + backward + SGD update
//   matmul_1024:   1024^3 product on the tape vs Eigen's own GEMM
#include <benchmark/benchmark.h>

#include "autodiff/autodiff.h"
#include "common/parallel.h"
#include "common/rng.h"

namespace ad = pm::ad;
using M = ad::Matrix<float>;

namespace {

M random(int rows, int cols, pm::Rng& rng, double scale = 1.0) {
  M m(rows, cols);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.uniform(-scale, scale));
  return m;
}

constexpr int chain = 1000;

void tape_overhead_forward(benchmark::State& state) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  pm::Rng rng(1);
  ad::Parameter<float> p("x", random(4, 4, rng));
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.clear();
    auto x = tape.leaf(p);
    auto y = x;
    for (int i = 0; i < chain; ++i) y = ad::add(y, x);
    benchmark::DoNotOptimize(y.value().data());
  }
  state.counters["ns_per_op"] = benchmark::Counter(static_cast<double>(state.iterations()) * chain,
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void tape_overhead_backward(benchmark::State& state) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  pm::Rng rng(1);
  ad::Parameter<float> p("x", random(4, 4, rng));
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.clear();
    auto x = tape.leaf(p);
    auto y = x;
    for (int i = 0; i < chain; ++i) y = ad::add(y, x);
    tape.backward(ad::sum(y));
    benchmark::DoNotOptimize(p.grad.data());
  }
  state.counters["ns_per_op"] = benchmark::Counter(static_cast<double>(state.iterations()) * chain,
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void mlp_step(benchmark::State& state) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  pm::Rng rng(2);
  const int batch = 4096, width = 256;
  const M x = random(batch, width, rng), target = random(batch, width, rng);
  std::vector<ad::Parameter<float>> params;
  for (int l = 0; l < 3; ++l) {
    params.emplace_back(std::string(1, 'w').append(std::to_string(l)), random(width, width, rng, 1.0 / 16));
    params.emplace_back(std::string(1, 'b').append(std::to_string(l)), M::Zero(1, width));
  }
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.clear();
    auto h = tape.constant(x);
    for (int l = 0; l < 3; ++l) {
      h = ad::matmul(h, tape.leaf(params[2 * l])) + tape.leaf(params[2 * l + 1]);
      if (l < 2) h = ad::relu(h);
    }
    auto loss = ad::mean(ad::square(h - tape.constant(target)));
    for (auto& p : params) p.zero_grad();
    tape.backward(loss);
    for (auto& p : params) p.value -= 0.01f * p.grad;
    benchmark::DoNotOptimize(loss.item());
  }
  state.counters["ms_per_step"] = benchmark::Counter(static_cast<double>(state.iterations()) / 1000.0,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void matmul_tape(benchmark::State& state) {
  pm::ThreadLimit limit(static_cast<int>(state.range(0)));
  pm::Rng rng(3);
  const int n = 1024;
  const M a = random(n, n, rng), b = random(n, n, rng);
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.clear();
    auto c = ad::matmul(tape.constant(a), tape.constant(b));
    benchmark::DoNotOptimize(c.value().data());
  }
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * n * n * n * static_cast<double>(state.iterations()) / 1e9,
                                                benchmark::Counter::kIsRate);
}

void matmul_eigen(benchmark::State& state) {
  pm::Rng rng(3);
  const int n = 1024;
  const M a = random(n, n, rng), b = random(n, n, rng);
  M c(n, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * n * n * n * static_cast<double>(state.iterations()) / 1e9,
                                                benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(tape_overhead_forward)->Arg(1)->Arg(2)->UseRealTime();
BENCHMARK(tape_overhead_backward)->Arg(1)->Arg(2)->UseRealTime();
BENCHMARK(mlp_step)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(matmul_tape)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(matmul_eigen)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

BENCHMARK_MAIN();
