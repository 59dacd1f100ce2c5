#include "optim/objective.h"

#include "common/error.h"
#include "geometry/sampling.h"

namespace pm::optim {

Target::Target(ad::Matrix<float> p, ad::Matrix<float> n) : points(std::move(p)), normals(std::move(n)) {
  if (points.rows() == 0 || points.cols() != 3 || normals.rows() != points.rows() || normals.cols() != 3)
    throw InputError("objective target: expected matching #Q x 3 points and normals");
  grid.build(geo::PointGrid<float>::Points(points));
}

ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& s, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng) {
  namespace ops = pm::ad;
  ad::Tape<float>& tape = V.tape();
  const ObjectiveWeights& w = options.weights;
  ObjectiveTerms terms;
  const geo::MatX3f vertices = V.value();

  std::vector<int> p_to_q;
  std::vector<int> q_to_p;
  std::vector<float> squared;
  if (w.chamfer != 0) {
    // Structure: resample the current surface, then match both ways (off the tape).
    ad::Tensor<float> P;
    if (options.mesh_samples > 0) {
      const geo::SurfaceSamples samples =
          geo::AreaSampler(vertices.cast<double>(), s.F).sample(options.mesh_samples, rng);
      P = surface_points(V, s, ad::as_span(samples.face), ad::Matrix<float>(samples.bary.cast<float>()));
    } else {
      P = V;
    }
    const geo::PointGrid<float>::Points p_values = P.value();
    std::vector<int> forward;
    target.grid.nearest_all(p_values, forward, squared);
    const geo::PointGrid<float> mesh_grid(p_values);
    mesh_grid.nearest_all(geo::PointGrid<float>::Points(target.points), q_to_p, squared);
    terms.chamfer = chamfer_loss(P, tape.constant(target.points), forward, q_to_p);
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
    // n_gt per face: the normal of the target point nearest to the face centroid.
    geo::PointGrid<float>::Points centroids(s.F.rows(), 3);
    for (Eigen::Index f = 0; f < s.F.rows(); ++f)
      centroids.row(f) = (vertices.row(s.F(f, 0)) + vertices.row(s.F(f, 1)) + vertices.row(s.F(f, 2))) / 3.0f;
    target.grid.nearest_all(centroids, p_to_q, squared);
    ad::Matrix<float> target_normals(s.F.rows(), 3);
    for (Eigen::Index f = 0; f < s.F.rows(); ++f) target_normals.row(f) = target.normals.row(p_to_q[static_cast<std::size_t>(f)]);
    accumulate(terms.normal, normal_loss(V, s, target_normals), w.normal);
  }
  if (w.normal_consistency != 0) accumulate(terms.normal_consistency, normal_consistency_loss(V, s), w.normal_consistency);
  if (!terms.total.valid()) throw InputError("objective: every weight is zero");
  return terms;
}

}  // namespace pm::optim
