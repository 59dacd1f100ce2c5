#include <doctest/doctest.h>
#include <utility>
#include <vector>


#include "common/error.h"
#include "geometry/inside.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_checks.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/phantom/placement.h"
#include "geometry/smoothing.h"
#include "tests/support/sanitizers.h"
#include "geometry/io/mesh_io.h"
#include "geometry/marching_cubes.h"
#include "geometry/metrics.h"
#include "geometry/surface_distance.h"
#include "tests/support/run.h"
#include "tests/support/sagittal.h"
#include "tests/support/shared_data.h"

using namespace pm;

namespace {

// An ellipsoid organ (semi-axes 30, 20, 15 mm) as a sagittal MRI mask.
geo::Mask ellipsoid_mask() {
  geo::Mesh e = geo::icosphere(5);
  e.V.col(0) *= 30;
  e.V.col(1) *= 20;
  e.V.col(2) *= 15;
  return test::sagittal_mask(e, 5.0, 1.0, 6.0, 1);
}

}  // namespace

TEST_CASE("cold-start fit: closed genus-0 template on the organ, loss falls, deterministic by seed") {
  const geo::Mask mask = ellipsoid_mask();
  const recon::InitialSurface initial = recon::initial_surface(mask, "ellipsoid");
  recon::FitOptions options;
  options.iterations = 250;
  options.template_level = 3;
  options.log_every = 50;
  options.seed = 3;
  const recon::FitResult fit = recon::fit_template(initial.mesh, options, &initial.mask);
  const geo::MeshReport report = geo::check_mesh(fit.mesh);
  CHECK(report.boundary_edges == 0);
  CHECK(report.components == 1);
  CHECK(report.genus == 0);
  CHECK(report.outward);
  REQUIRE(fit.log.size() >= 2);
  CHECK(fit.log.back().total < 0.2 * fit.log.front().total);
  CHECK(fit.log.back().dsc > fit.log.front().dsc);
  CHECK(fit.final_terms.dsc > 0.9);
  // The canonical result maps exactly onto the world result.
  CHECK((fit.frame.to_world(fit.canonical.V) - fit.mesh.V).cwiseAbs().maxCoeff() < 1e-9);
  const recon::FitResult again = recon::fit_template(initial.mesh, options, &initial.mask);
  CHECK(again.mesh.V == fit.mesh.V);
  recon::FitOptions negative;
  negative.iterations = -1;
  CHECK_THROWS_AS(recon::fit_template(initial.mesh, negative), InputError);
}

TEST_CASE("cold-start fit: an ellipsoid start sits on an ellipsoidal organ, coarse-to-fine ends on the fine template") {
  const geo::Mask mask = ellipsoid_mask();
  const recon::InitialSurface initial = recon::initial_surface(mask, "ellipsoid");
  recon::FitOptions start_only;
  start_only.iterations = 0;
  start_only.start_shape = recon::FitStart::sphere;
  start_only.coarse_levels = 0;
  start_only.template_level = 3;
  const double sphere_chamfer = recon::fit_template(initial.mesh, start_only).final_terms.chamfer;
  start_only.start_shape = recon::FitStart::ellipsoid;
  const recon::FitResult ellipsoid = recon::fit_template(initial.mesh, start_only, &initial.mask);
  CHECK(ellipsoid.final_terms.chamfer < 0.1 * sphere_chamfer);
  CHECK(ellipsoid.final_terms.dsc > 0.85);  // before a single step

  recon::FitOptions coarse;
  coarse.iterations = 150;
  coarse.template_level = 3;
  coarse.coarse_levels = 2;
  coarse.log_every = 1;
  const recon::FitResult fit = recon::fit_template(initial.mesh, coarse, &initial.mask);
  CHECK(fit.mesh.V.rows() == geo::icosphere(3).V.rows());
  CHECK(fit.mesh.F == geo::icosphere(3).F);
  REQUIRE(fit.log.size() == 151);  // every iteration once over the levels, then the final row
  for (std::size_t k = 0; k + 1 < fit.log.size(); ++k) CHECK(fit.log[k].iteration == static_cast<int>(k));
  CHECK(geo::check_mesh(fit.mesh).fe_ready());
  CHECK(fit.final_terms.dsc > 0.9);
  recon::FitOptions bad;
  bad.coarse_levels = -1;
  CHECK_THROWS_AS(recon::fit_template(initial.mesh, bad), InputError);
}

TEST_CASE("cold-start fit on real organs: closer to the true surface than marching cubes, untangled, mask-consistent" * pm::test::needs_shared_data()) {
  // The atlas meshes as sagittal MRI masks (5 mm x 0.7 mm); the bounds are looser than the
  // bench's table (bench/bench_fidelity.cpp, docs/fidelity.md).
  for (const std::string name : {"hra_male_bladder", "hra_female_uterus"}) {
    CAPTURE(name);
    const geo::Mesh truth = geo::read_mesh(test::shared_data("real/meshes/" + name + ".stl"));
    const geo::Mask mask = test::sagittal_mask(truth);
    recon::InitialSurfaceOptions mc_options, target_options;
    target_options.method = recon::default_fit_target;
    const recon::InitialSurface mc = recon::initial_surface(mask, name, mc_options);
    const recon::InitialSurface target = recon::initial_surface(mask, name, target_options);
    recon::FitOptions options;
    const recon::FitResult fit = recon::fit_template(target.mesh, options, &target.mask);
    Rng rng(1), rng_mc(1);
    const double fit_distance = geo::surface_distances(fit.mesh, truth, 20000, rng).mean_symmetric;
    const double mc_distance = geo::surface_distances(mc.mesh, truth, 20000, rng_mc).mean_symmetric;
    MESSAGE(name << ": fit " << fit_distance << " mm, marching cubes " << mc_distance << " mm, native DSC "
                 << fit.final_terms.dsc << ", untangled " << fit.self_intersections_fitted << " pairs");
    CHECK(fit_distance < (name == "hra_male_bladder" ? 0.5 : 0.75) * mc_distance);
    CHECK(fit.final_terms.dsc >= 0.975);
    CHECK(fit.self_intersections == 0);
    const geo::MeshReport report = geo::check_mesh(fit.mesh);
    INFO(report.summary());
    CHECK(report.fe_ready());
    if (name != "hra_female_uterus") continue;
    // Untangling and the polish after it, on the fit that folds there: the previous default
    // (the paper's objective with Laplacian weight 2, fitted to the slice interpolation).
    recon::FitOptions folding;
    folding.data = recon::FitData::initial_surface;
    folding.objective = recon::interpolation_fit_objective();
    folding.target_points = 5000;
    const recon::FitResult folded = recon::fit_template(target.mesh, folding, &target.mask);
    CHECK(folded.self_intersections_fitted > 0);  // so that untangling is exercised
    CHECK(folded.self_intersections == 0);
    CHECK(geo::check_mesh(folded.mesh).fe_ready());
    // ... and the polish: kept, and no farther from the truth than the untangled fit.
    CHECK(folded.polished);
    recon::FitOptions no_polish = folding;
    no_polish.polish_iterations = 0;
    const recon::FitResult unpolished = recon::fit_template(target.mesh, no_polish, &target.mask);
    Rng rng_f(1), rng_u(1);
    const double folded_distance = geo::surface_distances(folded.mesh, truth, 20000, rng_f).mean_symmetric;
    const double unpolished_distance = geo::surface_distances(unpolished.mesh, truth, 20000, rng_u).mean_symmetric;
    MESSAGE(name << ": previous default " << folded_distance << " mm, without the polish " << unpolished_distance << " mm");
    CHECK(!unpolished.polished);
    CHECK(folded_distance <= unpolished_distance + 0.01);
    CHECK(fit_distance < folded_distance);  // the default is closer than the previous one
  }
}

TEST_CASE("fidelity (issue 18, looser than docs/fidelity.md): the default fit is closer to each real organ than the 3D Slicer pipeline at two placements" *
          pm::test::needs_shared_data() * pm::test::not_under_sanitizers()) {
  // The in-house windowed sinc is the Slicer pipeline's filter (marching cubes, 20 iterations,
  // pass band 0.01, normalised coordinates; equal to VTK's to 3e-14 mm). The bench measures 8
  // placements and finds the fit closer at every one (by 5-63 %, least on the uterus); here 2
  // placements, each closer, and 15 % closer over the six.
  double fit_sum = 0, slicer_sum = 0;
  for (const std::string name : {"hra_male_bladder", "hra_female_uterus", "hra_male_rectum"}) {
    const geo::Mesh mesh = geo::read_mesh(test::shared_data("real/meshes/" + name + ".stl"));
    for (int k : {0, 3}) {
      CAPTURE(name);
      CAPTURE(k);
      const phantom::PlacedAnatomy placed = phantom::place({&mesh}, {1}, phantom::placement(k, 8));
      const geo::Mesh& truth = placed.truth[0];
      recon::InitialSurfaceOptions interpolated;
      interpolated.method = recon::default_fit_target;
      const recon::InitialSurface initial = recon::initial_surface(placed.labels, {1}, name, interpolated);
      const recon::InitialSurface mc = recon::initial_surface(placed.labels, {1}, name);
      const recon::FitResult fit = recon::fit_template(initial.mesh, recon::FitOptions{}, &initial.mask);
      const geo::Mesh slicer = geo::smooth(mc.mesh, geo::Smoother::windowed_sinc);
      Rng r1(1), r2(1);
      const geo::SurfaceDistances d_fit = geo::surface_distances(fit.mesh, truth, 20000, r1);
      const geo::SurfaceDistances d_slicer = geo::surface_distances(slicer, truth, 20000, r2);
      MESSAGE(name << " p" << k << ": fit " << d_fit.mean_symmetric << " mm (HD95 " << d_fit.hd95 << "), windowed sinc "
                   << d_slicer.mean_symmetric << " mm (HD95 " << d_slicer.hd95 << "), native DSC " << fit.final_terms.dsc);
      CHECK(d_fit.mean_symmetric < d_slicer.mean_symmetric);
      CHECK(fit.final_terms.dsc >= 0.97);
      CHECK(geo::check_mesh(fit.mesh).fe_ready());
      fit_sum += d_fit.mean_symmetric;
      slicer_sum += d_slicer.mean_symmetric;
    }
  }
  CHECK(fit_sum < 0.85 * slicer_sum);
}

// The retry test's fits: small and short.
namespace {

recon::FitOptions small_fit(int iterations, double min_native_dsc) {
  recon::FitOptions o;
  o.iterations = iterations;
  o.template_level = 3;
  o.coarse_levels = 1;
  o.target_points = 2000;
  o.min_native_dsc = min_native_dsc;
  return o;
}

}  // namespace

TEST_CASE("build: a FitOptions copied from one the compiler knows has its weights (g++ 12 miscompiled this)") {
  // g++ 12.2 with -march=native on an AVX-512 machine (-mno-avx512f, tuned for 256-bit vectors)
  // built `longer` below with Laplacian and normal weights of 1: the basic-block vectoriser
  // broadcast the first weight over four (1, 1, 1, 1 for 1, 1, 0, 0). CMakeLists.txt turns that
  // vectoriser off for g++ < 13; this is the program that showed it.
  recon::FitOptions plain;
  plain.iterations = 60;
  recon::FitOptions longer = plain;
  longer.iterations = 120;
  const optim::ObjectiveWeights& a = plain.objective.weights;
  const optim::ObjectiveWeights& b = longer.objective.weights;
  const optim::ObjectiveWeights expected = recon::default_fit_objective().weights;
  CHECK(a.laplacian == expected.laplacian);
  CHECK(a.normal == expected.normal);
  for (const auto& [x, y] : {std::pair{a.chamfer, b.chamfer}, {a.edge, b.edge}, {a.laplacian, b.laplacian}, {a.normal, b.normal},
                             {a.normal_consistency, b.normal_consistency}, {a.edge_length, b.edge_length},
                             {a.laplacian_norm, b.laplacian_norm}, {a.exclusion, b.exclusion}})
    CHECK(x == y);
  CHECK(longer.iterations == 120);
  CHECK(longer.min_native_dsc == plain.min_native_dsc);
}

TEST_CASE("fit: a fit that ends below min_native_dsc runs again from its start with retry_factor x the iterations") {
  const geo::Mask mask = ellipsoid_mask();
  const recon::InitialSurface initial = recon::initial_surface(mask, "ellipsoid");
  const recon::FitOptions plain = small_fit(60, 0), longer = small_fit(120, 0);
  REQUIRE(longer.objective.weights.laplacian == plain.objective.weights.laplacian);
  REQUIRE(longer.objective.weights.normal == plain.objective.weights.normal);
  const recon::FitResult short_run = recon::fit_template(initial.mesh, plain, &initial.mask);
  const recon::FitResult long_run = recon::fit_template(initial.mesh, longer, &initial.mask);
  CHECK_FALSE(short_run.retry.ran);
  CHECK(short_run.iterations_run == 60);

  // Above 1 every surface is below it: the rerun happens, from the same start and seed.
  recon::FitOptions always = small_fit(60, 1.5);
  always.log_every = 20;
  std::vector<int> seen;
  const recon::FitResult r = recon::fit_template(initial.mesh, always, &initial.mask, nullptr,
                                                 [&](int it, double) { seen.push_back(it); });
  REQUIRE(r.retry.ran);
  CHECK(r.retry.iterations == 120);
  CHECK(r.iterations_run == 180);
  CHECK(r.retry.first_native_dsc == short_run.final_terms.dsc);
  CHECK(r.retry.kept == (long_run.final_terms.dsc >= short_run.final_terms.dsc));
  const recon::FitResult& expected = r.retry.kept ? long_run : short_run;
  CHECK(r.mesh.V == expected.mesh.V);  // exactly the run it kept
  CHECK(r.iterations == expected.iterations);
  CHECK(r.log.back().iteration == expected.iterations);  // the kept run's rows
  REQUIRE(seen.size() == 180u);  // progress sees the first run, then the rerun from 0
  CHECK(seen[59] == 59);
  CHECK(seen[60] == 0);
  CHECK(seen.back() == 119);
  CHECK(r.seconds >= short_run.seconds * 0.5);

  // Reached: no rerun, the same bytes as with the rule off. Without a mask: nothing to measure.
  const recon::FitOptions reached = small_fit(60, 0.5);
  const recon::FitResult q = recon::fit_template(initial.mesh, reached, &initial.mask);
  CHECK(short_run.final_terms.dsc > 0.5);
  CHECK_FALSE(q.retry.ran);
  CHECK(q.mesh.V == short_run.mesh.V);
  const recon::FitResult no_mask = recon::fit_template(initial.mesh, always);
  CHECK_FALSE(no_mask.retry.ran);
  CHECK(no_mask.iterations_run == 60);

  recon::FitOptions bad = small_fit(60, -0.1);
  CHECK_THROWS_AS(recon::fit_template(initial.mesh, bad, &initial.mask), InputError);
  bad = small_fit(60, 0.98);
  bad.retry_factor = 0.5;
  CHECK_THROWS_AS(recon::fit_template(initial.mesh, bad, &initial.mask), InputError);
}

TEST_CASE("fidelity: the real uterus where 1000 iterations end below native DSC 0.98 is fitted again and reaches it, closer to the truth over the reruns" *
          pm::test::needs_shared_data() * pm::test::not_under_sanitizers()) {
  // Placements 1, 2, 6 and 7 of bench_fidelity's 8 (docs/fidelity.md), where the first run ends
  // at 0.977-0.983: a placement below 0.98 is rerun, one above it is not (the same bytes). A
  // rerun is closer to the mask; it is not always closer to the truth (session 13: p2 0.305 ->
  // 0.308 mm, p6 0.330 -> 0.321, p7 0.339 -> 0.327), so each may be at most 2 % farther, and
  // the reruns together must be closer.
  const geo::Mesh mesh = geo::read_mesh(test::shared_data("real/meshes/hra_female_uterus.stl"));
  int rerun = 0;
  double sum_first = 0, sum_fit = 0;
  for (int k : {1, 2, 6, 7}) {
    CAPTURE(k);
    const phantom::PlacedAnatomy placed = phantom::place({&mesh}, {1}, phantom::placement(k, 8));
    recon::InitialSurfaceOptions interpolated;
    interpolated.method = recon::default_fit_target;
    const recon::InitialSurface initial = recon::initial_surface(placed.labels, {1}, "uterus", interpolated);
    recon::FitOptions once;
    once.min_native_dsc = 0;
    const recon::FitResult first = recon::fit_template(initial.mesh, once, &initial.mask);
    const recon::FitResult fit = recon::fit_template(initial.mesh, recon::FitOptions{}, &initial.mask);
    Rng r1(1), r2(1);
    const double d_first = geo::surface_distances(first.mesh, placed.truth[0], 20000, r1).mean_symmetric;
    const double d_fit = geo::surface_distances(fit.mesh, placed.truth[0], 20000, r2).mean_symmetric;
    MESSAGE("uterus p" << k << ": 1000 iterations " << d_first << " mm (native DSC " << first.final_terms.dsc << "), default "
                       << d_fit << " mm (" << fit.final_terms.dsc << ", " << fit.iterations_run << " iterations)");
    CHECK(geo::check_mesh(fit.mesh).fe_ready());
    if (first.final_terms.dsc >= 0.98) {
      CHECK_FALSE(fit.retry.ran);
      CHECK(fit.mesh.V == first.mesh.V);
      continue;
    }
    ++rerun;
    CHECK(fit.retry.ran);
    CHECK(fit.retry.kept);
    CHECK(fit.retry.first_native_dsc == first.final_terms.dsc);
    CHECK(fit.iterations_run == 3000);
    CHECK(fit.final_terms.dsc >= 0.98);
    CHECK(d_fit < 1.02 * d_first);
    sum_first += d_first;
    sum_fit += d_fit;
  }
  CHECK(rerun >= 1);  // so that the rule is exercised
  CHECK(sum_fit < sum_first);
}

TEST_CASE("fit: the fine level's learning rate decays to final_lr_factor x, so the last steps are that much shorter") {
  const geo::Mask mask = ellipsoid_mask();
  const recon::InitialSurface initial = recon::initial_surface(mask, "ellipsoid");
  // The largest vertex move (mm) of the last step, from the iterations' surfaces.
  const auto last_step = [&](double factor) {
    recon::FitOptions o;
    o.iterations = 60;
    o.template_level = 3;
    o.coarse_levels = 0;
    o.untangle = false;
    o.final_lr_factor = factor;
    o.log_every = 1;
    std::vector<geo::MatX3d> seen;
    o.log_observer = [&](int, const geo::Mesh& world) { seen.push_back(world.V); };
    const recon::FitResult fit = recon::fit_template(initial.mesh, o, &initial.mask);
    CHECK(geo::check_mesh(fit.mesh).fe_ready());
    REQUIRE(seen.size() >= 2);
    return (seen[seen.size() - 1] - seen[seen.size() - 2]).cwiseAbs().maxCoeff();
  };
  const double constant = last_step(1.0), decayed = last_step(0.01);
  CHECK(constant > 0);
  CHECK(decayed < 0.1 * constant);
  for (double bad : {0.0, -0.5, 1.5}) {
    recon::FitOptions o;
    o.final_lr_factor = bad;
    CHECK_THROWS_AS(recon::fit_template(initial.mesh, o), InputError);
  }
}

TEST_CASE("make_fit_target: points on the mask's staircase by default, on the initial surface on request or without a mask") {
  const geo::Mask mask = ellipsoid_mask();
  recon::InitialSurfaceOptions interpolated;
  interpolated.method = recon::SurfaceMethod::slice_interpolation;
  const recon::InitialSurface initial = recon::initial_surface(mask, "ellipsoid", interpolated);
  const geo::Mesh staircase = geo::marching_cubes(initial.mask);
  const geo::SurfaceDistance to_staircase(staircase.V, staircase.F), to_initial(initial.mesh.V, initial.mesh.F);
  auto max_distance = [](const recon::FitTarget& t, const geo::SurfaceDistance& surface) {
    const geo::MatX3d world = t.frame.to_world(t.target.points.cast<double>());
    return surface.distances(world).maxCoeff();
  };
  recon::FitOptions options;
  Rng rng(1);
  const recon::FitTarget on_mask = recon::make_fit_target(initial.mesh, &initial.mask, options, rng);
  CHECK(on_mask.target.points.rows() == options.target_points);
  CHECK(max_distance(on_mask, to_staircase) < 1e-3);
  CHECK(max_distance(on_mask, to_initial) > 0.5);  // the terraces are not the interpolated surface
  // The frame is the initial surface's either way (the start and the network's input use it).
  CHECK((on_mask.frame.center - geo::CanonicalFrame::of(initial.mesh.V).center).norm() < 1e-12);
  options.data = recon::FitData::initial_surface;
  const recon::FitTarget on_surface = recon::make_fit_target(initial.mesh, &initial.mask, options, rng);
  CHECK(max_distance(on_surface, to_initial) < 1e-3);
  options.data = recon::FitData::mask_staircase;
  const recon::FitTarget no_mask = recon::make_fit_target(initial.mesh, nullptr, options, rng);
  CHECK(max_distance(no_mask, to_initial) < 1e-3);
}
