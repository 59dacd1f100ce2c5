// Marching cubes throughput on a 256^3 mask of a few ellipsoids, single thread and all threads.
// Reported: wall time and process CPU time (on a loaded machine compare CPU times); the
// Mvoxels/s counter is per wall second.
// The same volume is written to $PELVIMESH_BENCH_VOLUME (default /tmp/pelvimesh_mc_256.raw:
// raw uint8, i fastest, 256 x 256 x 256, spacing 1) for bench/vtk_flying_edges.py.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "common/file_io.h"
#include "common/parallel.h"
#include "geometry/marching_cubes.h"

namespace {

const pm::geo::Mask& ellipsoids() {
  static const pm::geo::Mask mask = [] {
    const int n = 256;
    pm::geo::Mask m({n, n, n}, Eigen::Matrix4d::Identity(), 0);
    struct E { double cx, cy, cz, rx, ry, rz; };
    const E es[] = {{80, 90, 100, 50, 35, 60}, {170, 150, 130, 60, 70, 45},
                    {120, 190, 60, 30, 25, 40}, {190, 70, 190, 40, 50, 35}};
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          for (const E& e : es) {
            const double x = (i - e.cx) / e.rx, y = (j - e.cy) / e.ry, z = (k - e.cz) / e.rz;
            if (x * x + y * y + z * z < 1.0) m.at(i, j, k) = 1;
          }
    const char* env = std::getenv("PELVIMESH_BENCH_VOLUME");
    const std::string path = env ? env : "/tmp/pelvimesh_mc_256.raw";
    pm::write_file_atomic(path, std::string(m.data.begin(), m.data.end()));
    return m;
  }();
  return mask;
}

void run(benchmark::State& state, int threads) {
  const pm::geo::Mask& mask = ellipsoids();
  pm::ThreadLimit limit(threads);
  long faces = 0;
  for (auto _ : state) {
    const pm::geo::Mesh m = pm::geo::marching_cubes(mask);
    faces = m.F.rows();
    benchmark::DoNotOptimize(m.V.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(mask.size()));
  state.counters["faces"] = static_cast<double>(faces);
  state.counters["Mvoxels/s"] = benchmark::Counter(
      static_cast<double>(mask.size()) * 1e-6 * state.iterations(), benchmark::Counter::kIsRate);
}

// The scalar-field path (interpolated vertices) on the same volume as 0/1 floats, iso 0.5.
void BM_marching_cubes_field_1thread(benchmark::State& state) {
  const pm::geo::Mask& mask = ellipsoids();
  pm::geo::ScalarField field(mask.dims, mask.voxel_to_world);
  for (std::size_t i = 0; i < mask.size(); ++i) field.data[i] = mask.data[i] ? 0.0f : 1.0f;
  pm::ThreadLimit limit(1);
  for (auto _ : state) {
    const pm::geo::Mesh m = pm::geo::marching_cubes(field, 0.5f);
    benchmark::DoNotOptimize(m.V.data());
  }
  state.counters["Mvoxels/s"] = benchmark::Counter(
      static_cast<double>(field.size()) * 1e-6 * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_marching_cubes_mask_1thread(benchmark::State& state) { run(state, 1); }
void BM_marching_cubes_mask_all_threads(benchmark::State& state) { run(state, 0); }

}  // namespace

BENCHMARK(BM_marching_cubes_mask_1thread)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_marching_cubes_mask_all_threads)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_marching_cubes_field_1thread)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_MAIN();
