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

  // Structure (off the tape): resample the current surface. Then three tasks at once: the target
  // points nearest to the samples and to the face centroids (one batch: one pass over the target
  // grid, fuller SIMD groups); the samples nearest to the target points (grid over the samples);
  // and the terms that need no matches (edge, Laplacian, normal consistency), the only task that
  // touches the tape. The tape order, hence every bit, is the same whatever the thread count.
  ad::Tensor<float> P = V;
  if (w.chamfer != 0 && options.mesh_samples > 0) {
    work.sampler.build_table(vertices, s.F);
    work.sampler.draw(options.mesh_samples, rng, work.sample_face, work.sample_bary);
    P = surface_points(V, s, ad::as_span(work.sample_face), work.sample_bary);
  }
  const ad::Matrix<float>& samples = P.value();  // taken before the tape grows in another task
  const Eigen::Index np = w.chamfer != 0 ? samples.rows() : 0;
  const Eigen::Index nf = w.normal != 0 ? s.F.rows() : 0;
  work.queries.resize(np + nf, 3);
  if (np > 0) work.queries.topRows(np) = samples;
  for (Eigen::Index f = 0; f < nf; ++f)  // n_gt per face: the normal of the target point nearest to its centroid
    work.queries.row(np + f) = (vertices.row(s.F(f, 0)) + vertices.row(s.F(f, 1)) + vertices.row(s.F(f, 2))) / 3.0f;
  ad::Tensor<float> edge, laplacian, consistency;
  pm::parallel_invoke(
      [&] {
        if (np + nf > 0) target.grid.nearest_all(work.queries, work.to_target, work.squared);
      },
      [&] {
        if (np == 0) return;
        work.mesh_grid.build(samples);
        work.mesh_grid.nearest_all(target.points, work.to_mesh, work.squared_mesh);
      },
      [&] {
        if (w.edge != 0) edge = edge_loss(V, s);
        if (w.laplacian != 0) laplacian = laplacian_loss(V, s);
        if (w.normal_consistency != 0) consistency = normal_consistency_loss(V, s);
      });
  auto accumulate = [&](ad::Tensor<float>& term, ad::Tensor<float> value, double weight) {
    term = value;
    const ad::Tensor<float> weighted = ops::mul(value, static_cast<float>(weight));
    terms.total = terms.total.valid() ? ops::add(terms.total, weighted) : weighted;
  };
  if (w.chamfer != 0)
    accumulate(terms.chamfer,
               chamfer_loss(P, tape.constant(target.points),
                            std::span<const int>(work.to_target.data(), static_cast<std::size_t>(np)), work.to_mesh),
               w.chamfer);
  if (w.edge != 0) accumulate(terms.edge, edge, w.edge);
  if (w.laplacian != 0) accumulate(terms.laplacian, laplacian, w.laplacian);
  if (w.normal != 0) {
    work.target_normals.resize(nf, 3);
    for (Eigen::Index f = 0; f < nf; ++f)
      work.target_normals.row(f) = target.normals.row(work.to_target[static_cast<std::size_t>(np + f)]);
    accumulate(terms.normal, normal_loss(V, s, work.target_normals), w.normal);
  }
  if (w.normal_consistency != 0) accumulate(terms.normal_consistency, consistency, w.normal_consistency);
  if (!terms.total.valid()) throw InputError("objective: every weight is zero");
  return terms;
}

ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& s, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng) {
  ObjectiveWorkspace workspace;
  return evaluate_objective(V, s, target, options, rng, workspace);
}

}  // namespace pm::optim
