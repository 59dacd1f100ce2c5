#include "recon/fit.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/marching_cubes.h"
#include "geometry/metrics.h"
#include "geometry/sampling.h"
#include "geometry/self_intersection.h"
#include "geometry/untangle.h"
#include "optim/optimizer.h"
#include "optim/schedule.h"
#include "recon/template_start.h"

namespace pm::recon {

namespace {

// Iterations of each level, coarse first: the fine level gets half, the others share the rest.
std::vector<int> level_budget(int iterations, int levels) {
  if (levels == 1) return {iterations};
  std::vector<int> budget(static_cast<std::size_t>(levels));
  const int fine = iterations - iterations / 2;
  const int coarse = iterations - fine;
  for (int l = 0; l + 1 < levels; ++l) budget[static_cast<std::size_t>(l)] = coarse / (levels - 1) + (l < coarse % (levels - 1) ? 1 : 0);
  budget.back() = fine;
  return budget;
}

// geo::untangle on the current positions, booked in `result`; returns the new positions.
geo::MatX3d untangle(const geo::Mesh& mesh, FitResult& result) {
  const geo::UntangleResult u = geo::untangle(mesh);
  result.self_intersections = u.pairs_after;
  if (u.pairs_before == 0) return mesh.V;
  result.self_intersections_fitted += u.pairs_before;
  result.untangle_events += 1;
  result.untangled_vertices += u.moved_vertices;
  result.untangle_displacement = std::max(result.untangle_displacement, u.max_displacement);
  return u.mesh.V;
}

}  // namespace

FitTarget make_fit_target(const geo::Mesh& initial, const geo::Mask* mask, const FitOptions& options, Rng& rng) {
  if (options.target_points < 16) throw InputError("fit: at least 16 target points are needed");
  const geo::CanonicalFrame frame = geo::CanonicalFrame::of(initial.V);
  const bool staircase = mask && options.data == FitData::mask_staircase;
  const geo::Mesh staircase_surface = staircase ? geo::marching_cubes(*mask) : geo::Mesh{};
  const geo::Mesh& surface = staircase ? staircase_surface : initial;
  if (surface.F.rows() == 0) throw InputError("fit: the mask has no surface");
  const geo::MatX3d canonical_surface = frame.to_canonical(surface.V);
  const geo::SurfaceSamples samples = geo::sample_surface(canonical_surface, surface.F, options.target_points, rng);
  const geo::MatX3d normals = geo::sample_normals(canonical_surface, surface.F, samples);
  FitTarget result{frame, optim::Target(samples.points.cast<float>(), normals.cast<float>())};
  result.target.frame = frame;
  result.target.exclusion = options.exclusion;
  return result;
}

std::string convergence_csv_header() {
  return "organ,iteration,total,chamfer,edge,laplacian,normal,laplacian_norm,normal_consistency,dsc\n";
}

std::string convergence_csv_rows(const std::string& organ, const std::vector<FitLogRow>& log) {
  std::ostringstream csv;
  csv.precision(9);
  for (const FitLogRow& r : log)
    csv << organ << ',' << r.iteration << ',' << r.total << ',' << r.chamfer << ',' << r.edge << ',' << r.laplacian << ','
        << r.normal << ',' << r.laplacian_norm << ',' << r.normal_consistency << ','
        << (r.dsc >= 0 ? std::to_string(r.dsc) : std::string()) << '\n';
  return csv.str();
}

namespace {

// One run of the schedule (fit_template adds the retry).
FitResult fit_once(const geo::Mesh& initial, const FitOptions& options, const geo::Mask* mask, const geo::MatX3d* start,
                   const FitProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  FitResult result;
  Rng rng(options.seed);
  const FitTarget fit_target = make_fit_target(initial, mask, options, rng);
  const optim::Target& target = fit_target.target;
  result.frame = fit_target.frame;

  const int coarse_levels = start && !options.coarse_from_start ? 0 : std::min(options.coarse_levels, options.template_level);
  const int first_level = options.template_level - coarse_levels;
  const geo::IcosphereHierarchy hierarchy = geo::icosphere_hierarchy(options.template_level);
  const geo::Mesh& sphere = hierarchy.levels[static_cast<std::size_t>(options.template_level)];
  if (start && (start->rows() != sphere.V.rows() || start->cols() != 3))
    throw InputError("fit: the start positions do not match the template");
  const geo::MatX3d& first_sphere = hierarchy.levels[static_cast<std::size_t>(first_level)].V;
  ad::Matrix<float> positions =
      (start ? geo::MatX3d(start->topRows(first_sphere.rows()))
             : options.start_shape == FitStart::ellipsoid ? ellipsoid_start(first_sphere, target.points.cast<double>())
                                                          : first_sphere)
          .cast<float>();

  auto value = [](const ad::Tensor<float>& t) { return t.valid() ? static_cast<double>(t.item()) : 0.0; };
  auto snapshot = [&](int iteration, const optim::ObjectiveTerms& terms) {
    FitLogRow row{iteration, value(terms.total), value(terms.chamfer), value(terms.edge), value(terms.laplacian),
                  value(terms.normal), -1};
    row.laplacian_norm = value(terms.laplacian_norm);
    row.normal_consistency = value(terms.normal_consistency);
    return row;
  };
  auto world_mesh = [&](const ad::Matrix<float>& C, const geo::MatX3i& F) {
    return geo::Mesh{result.frame.to_world(C.cast<double>()), F};
  };

  const std::vector<int> budget = level_budget(options.iterations, coarse_levels + 1);
  ad::Tape<float> tape;
  optim::ObjectiveWorkspace workspace;  // reused by every evaluation below
  int it = 0;
  for (int level = first_level; level <= options.template_level; ++level) {
    const geo::MatX3i& F = hierarchy.levels[static_cast<std::size_t>(level)].F;
    if (level > first_level) {  // subdivide the fitted coarse mesh
      const auto& parents = hierarchy.parents[static_cast<std::size_t>(level - 1)];
      ad::Matrix<float> fine(static_cast<Eigen::Index>(parents.size()), 3);
      for (std::size_t v = 0; v < parents.size(); ++v)
        fine.row(static_cast<Eigen::Index>(v)) = 0.5f * (positions.row(parents[v][0]) + positions.row(parents[v][1]));
      positions = std::move(fine);
    }
    const optim::MeshStructure structure = optim::MeshStructure::from_faces(F, static_cast<int>(positions.rows()));
    ad::Parameter<float> V("vertices", positions);
    std::unique_ptr<optim::Adam<float>> adam;
    std::unique_ptr<optim::Sgd<float>> sgd;
    if (options.optimizer == Optimizer::adam)
      adam = std::make_unique<optim::Adam<float>>(optim::ParameterList<float>{&V}, optim::AdamOptions{.lr = options.learning_rate});
    else
      sgd = std::make_unique<optim::Sgd<float>>(optim::ParameterList<float>{&V},
                                                optim::SgdOptions{.lr = options.learning_rate, .momentum = options.momentum});
    const int begin = it, end = it + budget[static_cast<std::size_t>(level - first_level)];
    const optim::CosineSchedule fine_rate{.base = options.learning_rate,
                                          .min = options.learning_rate * options.final_lr_factor,
                                          .total = std::max(1, end - begin - 1)};
    const bool decay = level == options.template_level && options.final_lr_factor != 1.0;
    for (; it < end; ++it) {
      if (decay) {
        if (adam) adam->set_lr(fine_rate(it - begin));
        else sgd->set_lr(fine_rate(it - begin));
      }
      tape.clear();
      const optim::ObjectiveTerms terms = optim::evaluate_objective(tape.leaf(V), structure, target, options.objective, rng, workspace);
      V.zero_grad();
      tape.backward(terms.total);
      if (options.log_every > 0 && it % options.log_every == 0) {
        FitLogRow row = snapshot(it, terms);
        if (mask || options.log_observer) {
          const geo::Mesh world = world_mesh(V.value, F);
          if (mask) row.dsc = geo::dice_against_mask(world, *mask);
          if (options.log_observer) options.log_observer(it, world);
        }
        result.log.push_back(row);
      }
      if (progress) progress(it, value(terms.total));
      if (adam) adam->step();
      else sgd->step();
      if (options.untangle && options.untangle_every > 0 && (it + 1) % options.untangle_every == 0 && it + 1 < end)
        V.value = untangle(geo::Mesh{V.value.cast<double>(), F}, result).cast<float>();
    }
    positions = V.value;
  }

  geo::Mesh canonical{positions.cast<double>(), sphere.F};
  if (options.untangle) {
    canonical.V = untangle(canonical, result);  // also books the pairs left
    if (result.untangle_events > 0 && result.self_intersections == 0 && options.polish_iterations > 0) {
      const optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(canonical.V.rows()));
      ad::Parameter<float> V("vertices", canonical.V.cast<float>());
      optim::Adam<float> adam(optim::ParameterList<float>{&V}, optim::AdamOptions{.lr = options.learning_rate * options.polish_lr_scale});
      for (int k = 0; k < options.polish_iterations; ++k) {
        tape.clear();
        const optim::ObjectiveTerms terms = optim::evaluate_objective(tape.leaf(V), structure, target, options.objective, rng, workspace);
        V.zero_grad();
        tape.backward(terms.total);
        adam.step();
      }
      geo::Mesh polished{V.value.cast<double>(), sphere.F};
      const geo::UntangleResult u = geo::untangle(polished);
      if (u.pairs_after == 0) {
        if (u.pairs_before > 0) {
          result.self_intersections_fitted += u.pairs_before;
          result.untangle_events += 1;
          result.untangled_vertices += u.moved_vertices;
          result.untangle_displacement = std::max(result.untangle_displacement, u.max_displacement);
        }
        canonical.V = u.mesh.V;
        result.polished = true;
      }
    }
  } else {
    result.self_intersections = static_cast<int>(geo::self_intersections(canonical).size());
    result.self_intersections_fitted = result.self_intersections;
  }
  {  // the objective at the output positions
    const optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(canonical.V.rows()));
    ad::Parameter<float> V("vertices", canonical.V.cast<float>());
    tape.clear();
    ad::NoGradGuard no_grad(tape);
    const optim::ObjectiveTerms terms = optim::evaluate_objective(tape.leaf(V), structure, target, options.objective, rng, workspace);
    result.final_terms = snapshot(options.iterations, terms);
  }
  result.canonical = canonical;
  result.mesh = geo::Mesh{result.frame.to_world(canonical.V), sphere.F};
  if (mask) result.final_terms.dsc = geo::dice_against_mask(result.mesh, *mask);
  if (options.log_every > 0) {
    result.log.push_back(result.final_terms);
    if (options.log_observer) options.log_observer(options.iterations, result.mesh);
  }
  result.iterations = options.iterations;
  result.iterations_run = options.iterations;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace

int retry_iterations(const FitOptions& options) {
  return static_cast<int>(std::lround(options.iterations * options.retry_factor));
}

FitResult fit_template(const geo::Mesh& initial, const FitOptions& options, const geo::Mask* mask,
                       const geo::MatX3d* start, const FitProgress& progress) {
  if (options.iterations < 0) throw InputError("fit: iterations must be >= 0");
  if (options.coarse_levels < 0) throw InputError("fit: coarse levels must be >= 0");
  if (!(options.final_lr_factor > 0 && options.final_lr_factor <= 1))
    throw InputError("fit: the final learning-rate factor must be in (0, 1]");
  if (!(options.min_native_dsc >= 0)) throw InputError("fit: the minimum native DSC must be >= 0");
  if (!(options.retry_factor >= 1 && options.retry_factor <= 100))
    throw InputError("fit: the retry factor must be in [1, 100]");
  FitResult first = fit_once(initial, options, mask, start, progress);
  const int longer = retry_iterations(options);
  if (!mask || options.min_native_dsc <= 0 || longer <= options.iterations ||
      first.final_terms.dsc >= options.min_native_dsc)
    return first;
  FitOptions again_options = options;
  again_options.iterations = longer;
  FitResult again = fit_once(initial, again_options, mask, start, progress);
  const bool keep = again.final_terms.dsc >= first.final_terms.dsc && again.self_intersections <= first.self_intersections;
  const double first_dsc = first.final_terms.dsc, seconds = first.seconds + again.seconds;
  FitResult result = keep ? std::move(again) : std::move(first);
  result.retry = {.ran = true, .kept = keep, .first_native_dsc = first_dsc, .iterations = longer};
  result.iterations_run = options.iterations + longer;
  result.seconds = seconds;
  return result;
}

}  // namespace pm::recon
