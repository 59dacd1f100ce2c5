// What helps a surface's worst tetrahedra: one closed surface meshed with pelvimesh tetra's
// defaults and with Gmsh-side alternatives (its optimiser at a higher threshold, extra passes,
// HXT, a 3 mm element size), each reported with the quality of paper Table 3 (SICN min and mean
// of the 10 worst, gamma min, inverted), the tet count, the time, and where the worst tets sit
// (how many of the 10 worst have all four nodes on the model's boundary surface).
// An exploration, not a test: it prints, it asserts nothing (docs/tetra.md has the conclusions).
//
// Usage: bench_tetra_settings SURFACE   e.g. ../shared/data/real/meshes/hra_male_bladder.stl
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "common/error.h"
#include "geometry/io/mesh_io.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"

namespace {

using namespace pm;
using namespace pm::tetra;

// Nodes on the model's boundary: those of the tet faces that belong to one tet only.
std::vector<bool> boundary_nodes(const TetMesh& m) {
  std::map<std::array<int, 3>, int> faces;
  for (Eigen::Index t = 0; t < m.T.rows(); ++t)
    for (int skip = 0; skip < 4; ++skip) {
      std::array<int, 3> f{};
      for (int k = 0, n = 0; k < 4; ++k)
        if (k != skip) f[static_cast<std::size_t>(n++)] = m.T(t, k);
      std::sort(f.begin(), f.end());
      ++faces[f];
    }
  std::vector<bool> on(static_cast<std::size_t>(m.V.rows()), false);
  for (const auto& [f, count] : faces)
    if (count == 1)
      for (int v : f) on[static_cast<std::size_t>(v)] = true;
  return on;
}

struct Setting {
  std::string name;
  TetraOptions options;
};

std::vector<Setting> settings() {
  std::vector<Setting> s(6);
  s[0].name = "default";
  s[1].name = "Gmsh optimiser, threshold 0.5";
  s[1].options.gmsh_optimize = true;
  s[1].options.optimize_threshold = 0.5;
  s[2].name = "Gmsh optimiser, threshold 0.5 + 3 passes";
  s[2].options = s[1].options;
  s[2].options.extra_passes = 3;
  s[3].name = "HXT";
  s[3].options.algorithm = TetAlgorithm::hxt;
  s[4].name = "size 3 mm";
  s[4].options.element_size = 3.0;
  s[5].name = "size 3 mm, Gmsh optimiser, threshold 0.5 + 3 passes";
  s[5].options = s[2].options;
  s[5].options.element_size = 3.0;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: bench_tetra_settings SURFACE\n");
    return 2;
  }
  try {
    const geo::Mesh surface = geo::read_mesh(argv[1]);
    std::printf("%s: %ld vertices, %ld faces\n\n", argv[1], static_cast<long>(surface.V.rows()),
                static_cast<long>(surface.F.rows()));
    std::printf("| setting | tets | s | SICN min | SICN worst 10 | gamma min | inverted | worst 10 all on surface | surface nodes of the worst |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (const Setting& s : settings()) {
      const auto t0 = std::chrono::steady_clock::now();
      const TetMesh m = tetrahedralize({surface}, s.options);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const QualityReport r = quality_report(m);
      const std::vector<TetQuality> q = tet_qualities(m);
      std::vector<int> order(static_cast<std::size_t>(m.T.rows()));
      std::iota(order.begin(), order.end(), 0);
      const std::size_t worst = std::min<std::size_t>(10, order.size());
      std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(worst), order.end(),
                        [&](int a, int b) { return q[a].sicn < q[b].sicn; });
      const std::vector<bool> on = boundary_nodes(m);
      auto surface_nodes_of = [&](int t) {
        int n = 0;
        for (int k = 0; k < 4; ++k) n += on[static_cast<std::size_t>(m.T(t, k))];
        return n;
      };
      int on_surface = 0, worst_surface_nodes = 0;
      for (std::size_t k = 0; k < worst; ++k) on_surface += surface_nodes_of(order[k]) == 4;
      if (worst > 0) worst_surface_nodes = surface_nodes_of(order[0]);
      std::printf("| %s | %d | %.2f | %.3f | %.3f | %.3f | %d | %d/%zu | %d |\n", s.name.c_str(), r.num_tets, seconds,
                  r.sicn.min, r.sicn.mean_worst10, r.gamma.min, r.inverted, on_surface, worst, worst_surface_nodes);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_tetra_settings: %s\n", e.what());
    return 1;
  }
  return 0;
}
