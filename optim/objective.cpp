#include "optim/objective.h"

#include "common/error.h"
#include "geometry/sampling.h"

namespace pm::optim {

Target::Target(ad::Matrix<float> p, ad::Matrix<float> n) : points(std::move(p)), normals(std::move(n)) {
  if (points.rows() == 0 || points.cols() != 3 || normals.rows() != points.rows() || normals.cols() != 3)
    throw InputError("objective target: expected matching #Q x 3 points and normals");
  grid.build(points);
}

ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& s, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng) {
  namespace ops = pm::ad;
  ad::Tape<float>& tape = V.tape();
  const ObjectiveWeights& w = options.weights;
  ObjectiveTerms terms;
  const ad::Matrix<float>& vertices = V.value();  // tape nodes never move while the tape grows
  if (vertices.rows() != s.num_vertices || vertices.cols() != 3)
    ad::throw_shape_error("evaluate_objective", "expected " + std::to_string(s.num_vertices) + " x 3 vertices, got " + V.shape());

  // Structure (off the tape): resample the current surface, then the target points nearest to the
  // samples and to the face centroids in one batch (one pass over the target grid, fuller SIMD
  // groups), then the samples nearest to the target points.
  ad::Tensor<float> P = V;
  if (w.chamfer != 0 && options.mesh_samples > 0) {
    const geo::SurfaceSamples samples = geo::AreaSampler(vertices.cast<double>(), s.F).sample(options.mesh_samples, rng);
    P = surface_points(V, s, ad::as_span(samples.face), ad::Matrix<float>(samples.bary.cast<float>()));
  }
  const Eigen::Index np = w.chamfer != 0 ? P.value().rows() : 0;
  const Eigen::Index nf = w.normal != 0 ? s.F.rows() : 0;
  geo::PointGrid<float>::Points queries(np + nf, 3);
  if (np > 0) queries.topRows(np) = P.value();
  for (Eigen::Index f = 0; f < nf; ++f)  // n_gt per face: the normal of the target point nearest to its centroid
    queries.row(np + f) = (vertices.row(s.F(f, 0)) + vertices.row(s.F(f, 1)) + vertices.row(s.F(f, 2))) / 3.0f;
  std::vector<int> to_target, matches;
  std::vector<float> squared;  // unused distances of the matches
  if (np + nf > 0) target.grid.nearest_all(queries, to_target, squared);
  if (w.chamfer != 0) {
    const geo::PointGrid<float> mesh_grid(P.value());
    mesh_grid.nearest_all(target.points, matches, squared);
    terms.chamfer = chamfer_loss(P, tape.constant(target.points), std::span<const int>(to_target.data(), static_cast<std::size_t>(np)),
                                 matches);
    terms.total = ops::mul(terms.chamfer, static_cast<float>(w.chamfer));
  }
  auto accumulate = [&](ad::Tensor<float>& term, ad::Tensor<float> value, double weight) {
    term = value;
    const ad::Tensor<float> weighted = ops::mul(value, static_cast<float>(weight));
    terms.total = terms.total.valid() ? ops::add(terms.total, weighted) : weighted;
  };
  if (w.edge != 0) accumulate(terms.edge, edge_loss(V, s), w.edge);
  if (w.laplacian != 0) accumulate(terms.laplacian, laplacian_loss(V, s), w.laplacian);
  if (w.normal != 0) {
    ad::Matrix<float> target_normals(nf, 3);
    for (Eigen::Index f = 0; f < nf; ++f) target_normals.row(f) = target.normals.row(to_target[static_cast<std::size_t>(np + f)]);
    accumulate(terms.normal, normal_loss(V, s, target_normals), w.normal);
  }
  if (w.normal_consistency != 0) accumulate(terms.normal_consistency, normal_consistency_loss(V, s), w.normal_consistency);
  if (!terms.total.valid()) throw InputError("objective: every weight is zero");
  return terms;
}

}  // namespace pm::optim
