#include "optim/objective.h"

#include "common/error.h"
#include "common/parallel.h"

namespace pm::optim {

Target::Target(ad::Matrix<float> p, ad::Matrix<float> n) : points(std::move(p)), normals(std::move(n)) {
  if (points.rows() == 0 || points.cols() != 3 || normals.rows() != points.rows() || normals.cols() != 3)
    throw InputError("objective target: expected matching #Q x 3 points and normals");
  grid.build(points);
}

ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& s, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng, ObjectiveWorkspace& work) {
  namespace ops = pm::ad;
  ad::Tape<float>& tape = V.tape();
  const ObjectiveWeights& w = options.weights;
  ObjectiveTerms terms;
  const ad::Matrix<float>& vertices = V.value();  // tape nodes never move while the tape grows
  if (vertices.rows() != s.num_vertices || vertices.cols() != 3)
    ad::throw_shape_error("evaluate_objective", "expected " + std::to_string(s.num_vertices) + " x 3 vertices, got " + V.shape());

  // Structure (off the tape): resample the current surface. Then three tasks at once, off the
  // tape: (a) the target points nearest to the samples and to the face centroids (one batch: one
  // pass over the target grid, fuller SIMD groups), then the normal term; (b) the samples nearest
  // to the target points (grid over the samples); (c) the other terms of V alone. The terms' values
  // and gradients go on the tape afterwards, in a fixed order: the same bits whatever the threads.
  ad::Tensor<float> P = V;
  if (w.chamfer != 0 && options.mesh_samples > 0) {
    work.sampler.build_table(vertices, s.F);
    work.sampler.draw(options.mesh_samples, rng, work.sample_face, work.sample_bary);
    P = surface_points(V, s, ad::as_span(work.sample_face), work.sample_bary);
  }
  const ad::Matrix<float>& samples = P.value();
  const Eigen::Index np = w.chamfer != 0 ? samples.rows() : 0;
  const Eigen::Index nf = w.normal != 0 ? s.F.rows() : 0;
  work.queries.resize(np + nf, 3);
  if (np > 0) work.queries.topRows(np) = samples;
  for (Eigen::Index f = 0; f < nf; ++f)  // n_gt per face: the normal of the target point nearest to its centroid
    work.queries.row(np + f) = (vertices.row(s.F(f, 0)) + vertices.row(s.F(f, 1)) + vertices.row(s.F(f, 2))) / 3.0f;
  // The target points of the chamfer's second direction: all, or a fresh draw.
  const Eigen::Index nq = target.points.rows();
  const bool drawn = np > 0 && options.target_samples > 0 && nq > options.target_samples;
  if (drawn) {
    work.target_subset.resize(options.target_samples, 3);
    for (Eigen::Index k = 0; k < options.target_samples; ++k) {
      work.target_subset.row(k) = target.points.row(static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(nq))));
    }
  }
  const ad::Matrix<float>& second = drawn ? work.target_subset : target.points;
  const bool gradients = tape.grad_enabled() && tape.needs_grad(V.id());
  auto gradient = [&](ad::Matrix<float>& g) { return gradients ? &g : nullptr; };
  float edge = 0, laplacian = 0, normal = 0, consistency = 0, edge_length = 0, laplacian_norm = 0, exclusion = 0;
  const bool excluding = w.exclusion != 0 && target.exclusion && !target.exclusion->neighbours.empty();
  pm::parallel_invoke(
      [&] {
        if (np + nf == 0) return;
        target.grid.nearest_all(work.queries, work.to_target, work.squared);
        if (nf == 0) return;
        work.target_normals.resize(nf, 3);
        for (Eigen::Index f = 0; f < nf; ++f)
          work.target_normals.row(f) = target.normals.row(work.to_target[static_cast<std::size_t>(np + f)]);
        normal = normal_term(vertices, s, work.target_normals, gradient(work.normal_gradient));
      },
      [&] {
        if (np == 0) return;
        work.mesh_grid.build(samples);
        work.mesh_grid.nearest_all(second, work.to_mesh, work.squared_mesh);
      },
      [&] {
        if (w.edge != 0) edge = edge_term(vertices, s, gradient(work.edge_gradient));
        if (w.laplacian != 0) laplacian = laplacian_term(vertices, s, gradient(work.laplacian_gradient));
        if (w.normal_consistency != 0)
          consistency = normal_consistency_term(vertices, s, gradient(work.consistency_gradient));
        if (w.edge_length != 0) edge_length = edge_length_term(vertices, s, gradient(work.edge_length_gradient));
        if (w.laplacian_norm != 0)
          laplacian_norm = laplacian_norm_term(vertices, s, gradient(work.laplacian_norm_gradient));
        if (excluding)
          exclusion = exclusion_term(vertices, *target.exclusion, target.frame, gradient(work.exclusion_gradient));
      });
  auto accumulate = [&](ad::Tensor<float>& term, ad::Tensor<float> value, double weight) {
    term = value;
    const ad::Tensor<float> weighted = ops::mul(value, static_cast<float>(weight));
    terms.total = terms.total.valid() ? ops::add(terms.total, weighted) : weighted;
  };
  if (w.chamfer != 0)
    accumulate(terms.chamfer,
               chamfer_loss(P, tape.constant(target.points), tape.constant(second),
                            std::span<const int>(work.to_target.data(), static_cast<std::size_t>(np)), work.to_mesh),
               w.chamfer);
  if (w.edge != 0) accumulate(terms.edge, record_term("edge_loss", V, edge, work.edge_gradient), w.edge);
  if (w.laplacian != 0)
    accumulate(terms.laplacian, record_term("laplacian_loss", V, laplacian, work.laplacian_gradient), w.laplacian);
  if (w.normal != 0) accumulate(terms.normal, record_term("normal_loss", V, normal, work.normal_gradient), w.normal);
  if (w.normal_consistency != 0)
    accumulate(terms.normal_consistency,
               record_term("normal_consistency_loss", V, consistency, work.consistency_gradient), w.normal_consistency);
  if (w.edge_length != 0)
    accumulate(terms.edge_length, record_term("edge_length_loss", V, edge_length, work.edge_length_gradient), w.edge_length);
  if (w.laplacian_norm != 0)
    accumulate(terms.laplacian_norm,
               record_term("laplacian_norm_loss", V, laplacian_norm, work.laplacian_norm_gradient), w.laplacian_norm);
  if (excluding)
    accumulate(terms.exclusion, record_term("exclusion_loss", V, exclusion, work.exclusion_gradient), w.exclusion);
  if (!terms.total.valid()) throw InputError("objective: every weight is zero");
  return terms;
}

ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& s, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng) {
  ObjectiveWorkspace workspace;
  return evaluate_objective(V, s, target, options, rng, workspace);
}

}  // namespace pm::optim
