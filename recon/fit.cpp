#include "recon/fit.h"

#include <chrono>
#include <memory>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "geometry/metrics.h"
#include "geometry/sampling.h"
#include "optim/optimizer.h"

namespace pm::recon {

FitResult fit_template(const geo::Mesh& initial, const FitOptions& options, const geo::Mask* mask,
                       const geo::MatX3d* start, const FitProgress& progress) {
  if (options.iterations < 0) throw InputError("fit: iterations must be >= 0");
  if (options.target_points < 16) throw InputError("fit: at least 16 target points are needed");
  const auto t0 = std::chrono::steady_clock::now();
  FitResult result;
  result.frame = geo::CanonicalFrame::of(initial.V);
  const geo::MatX3d canonical_surface = result.frame.to_canonical(initial.V);

  Rng rng(options.seed);
  const geo::SurfaceSamples target_samples = geo::sample_surface(canonical_surface, initial.F, options.target_points, rng);
  const geo::MatX3d target_normals = geo::sample_normals(canonical_surface, initial.F, target_samples);
  const optim::Target target(target_samples.points.cast<float>(), target_normals.cast<float>());

  const geo::Mesh sphere = geo::icosphere(options.template_level);
  const optim::MeshStructure structure = optim::MeshStructure::from_faces(sphere.F, static_cast<int>(sphere.V.rows()));
  if (start && (start->rows() != sphere.V.rows() || start->cols() != 3))
    throw InputError("fit: the start positions do not match the template");
  ad::Parameter<float> V("vertices", (start ? *start : sphere.V).cast<float>());

  std::unique_ptr<optim::Adam<float>> adam;
  std::unique_ptr<optim::Sgd<float>> sgd;
  if (options.optimizer == Optimizer::adam) adam = std::make_unique<optim::Adam<float>>(optim::ParameterList<float>{&V}, optim::AdamOptions{.lr = options.learning_rate});
  else sgd = std::make_unique<optim::Sgd<float>>(optim::ParameterList<float>{&V}, optim::SgdOptions{.lr = options.learning_rate, .momentum = options.momentum});

  auto value = [](const ad::Tensor<float>& t) { return t.valid() ? static_cast<double>(t.item()) : 0.0; };
  auto snapshot = [&](int iteration, const optim::ObjectiveTerms& terms) {
    FitLogRow row{iteration, value(terms.total), value(terms.chamfer), value(terms.edge), value(terms.laplacian),
                  value(terms.normal), -1};
    return row;
  };
  auto world_mesh = [&](const ad::Matrix<float>& C) {
    return geo::Mesh{result.frame.to_world(C.cast<double>()), sphere.F};
  };

  ad::Tape<float> tape;
  for (int it = 0; it < options.iterations; ++it) {
    tape.clear();
    const optim::ObjectiveTerms terms =
        optim::evaluate_objective(tape.leaf(V), structure, target, options.objective, rng);
    V.zero_grad();
    tape.backward(terms.total);
    if (options.log_every > 0 && it % options.log_every == 0) {
      FitLogRow row = snapshot(it, terms);
      if (mask) row.dsc = geo::dice_against_mask(world_mesh(V.value), *mask);
      result.log.push_back(row);
    }
    if (progress) progress(it, value(terms.total));
    if (adam) adam->step();
    else sgd->step();
  }
  // The objective at the final positions.
  {
    tape.clear();
    ad::NoGradGuard no_grad(tape);
    const optim::ObjectiveTerms terms = optim::evaluate_objective(tape.leaf(V), structure, target, options.objective, rng);
    result.final_terms = snapshot(options.iterations, terms);
    if (mask) result.final_terms.dsc = geo::dice_against_mask(world_mesh(V.value), *mask);
    if (options.log_every > 0) result.log.push_back(result.final_terms);
  }
  result.canonical = geo::Mesh{V.value.cast<double>(), sphere.F};
  result.mesh = world_mesh(V.value);
  result.iterations = options.iterations;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace pm::recon
