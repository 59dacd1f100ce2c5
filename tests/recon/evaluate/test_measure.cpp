#include <doctest/doctest.h>

#include <chrono>
#include <cmath>

#include "geometry/smoothing.h"
#include "recon/evaluate/measure.h"
#include "recon/evaluate/methods.h"
#include "recon/phantom/phantom.h"
#include "tests/support/sanitizers.h"

using namespace pm;

TEST_CASE("tet measures: the surface on which Gmsh's Delaunay never finished now finishes (the cap)" *
          pm::test::not_under_sanitizers()) {
  // Subject 2 of the seed-1 phantom cohort, bladder: its Laplacian-smoothed marching-cubes
  // surface kept Gmsh 4.8.4 refining for over 495 000 iterations (killed after 50 minutes) with
  // the paper's Table 3 settings and no cap; with tetra_options' cap it took 19.5 s.
  const phantom::Subject subject = phantom::generate_subject(1, 2);
  const int bladder = 1;
  eval::OrganData organ(subject.labels, bladder, "P002", &subject.surfaces[0]);
  const geo::Mesh smoothed = geo::smooth(organ.marching_cubes().mesh, geo::Smoother::laplacian);
  const tetra::TetraOptions options = eval::tetra_options(eval::TetSettings::paper, smoothed);
  CHECK(options.max_delaunay_iterations == 10 * smoothed.V.rows());
  CHECK(eval::tetra_options(eval::TetSettings::pipeline, smoothed).max_delaunay_iterations == 10 * smoothed.V.rows());

  eval::OrganResult r;
  const auto t0 = std::chrono::steady_clock::now();
  eval::measure_tets(smoothed, eval::TetSettings::paper, r);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  MESSAGE(smoothed.V.rows() << " surface vertices: " << r[eval::Metric::tets] << " tets, lowest SICN "
                            << r[eval::Metric::sicn_min] << ", error '" << r.tet_error << "', " << seconds << " s");
  CHECK(seconds < 300);
  // Finished: either a tet mesh (no inverted element) or a clean error, never both or neither.
  if (r.tet_error.empty()) {
    CHECK(r[eval::Metric::tets] > 0);
    CHECK(r[eval::Metric::tets_inverted] == 0);
  } else {
    CHECK(std::isnan(r[eval::Metric::tets]));
  }
}
