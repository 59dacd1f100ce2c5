// Stage 2 differentiates the fit's objective through the network: the gradient with respect to
// the weights is checked against central differences, and the objective evaluated on the
// network's (non-leaf) output gives the terms and the vertex gradient of a leaf with the same
// values.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "geometry/icosphere.h"
#include "optim/objective.h"
#include "recon/fit.h"
#include "recon/hot_start.h"
#include "tests/support/sagittal.h"

using namespace pm;

namespace {

struct Stage2Case {
  nn::ModelConfig config;
  std::unique_ptr<nn::Model<float>> model;
  nn::Batch batch;
  nn::BatchStructure structure;
  geo::MatX3d base;
  std::unique_ptr<optim::Target> target;
  optim::MeshStructure mesh;

  Stage2Case() {
    config.num_organs = 3;
    config.k = 8;
    config.cells_per_axis = 4;
    config.point_width = config.template_width = 8;
    config.unet_widths = {8, 12, 16};
    config.head_init_scale = 1.0;
    model = std::make_unique<nn::Model<float>>(config, nn::icosphere_template(3, 3), 4);
    geo::Mesh organ = geo::icosphere(4);
    organ.V = organ.V.array().rowwise() * Eigen::RowVector3d(28, 17, 13).array();
    recon::OrganInputOptions io;
    io.points = 300;
    const recon::OrganInput input = recon::make_organ_input(test::sagittal_mask(organ, 5.0, 1.5, 6.0, 1), "organ", io);
    batch = recon::organ_batch(input, 1);
    structure = nn::prepare_batch(batch, config.k, config.cells_per_axis);
    base = recon::base_vertices(recon::HotStartBase::ellipsoid, model->hierarchy().levels.front().V, input.points);
    recon::FitOptions fit;
    fit.target_points = 1500;
    Rng rng(0);
    target = std::make_unique<optim::Target>(recon::make_fit_target(input.initial.mesh, &input.initial.mask, fit, rng).target);
    mesh = optim::MeshStructure::from_faces(geo::icosphere(3).F, static_cast<int>(base.rows()));
  }

  float loss(ad::Tape<float>& tape, const optim::ObjectiveOptions& objective) {
    tape.clear();
    const ad::Tensor<float> V = recon::predicted_vertices(*model, tape, batch, structure, base);
    Rng rng(1);
    return optim::evaluate_objective(V, mesh, *target, objective, rng).total.item();
  }
};

}  // namespace

TEST_CASE("stage 2: the objective's gradient with respect to the weights matches central differences (float)") {
  Stage2Case c;
  // Mesh samples off (the vertices are the chamfer points): the sampler's face choice would
  // otherwise jump under a perturbation. The normal term off: its target normals are those of
  // the nearest target point, off the tape, so the term jumps when a match switches (with it the
  // numeric derivative scatters by 10-20%); chamfer, edge and Laplacian are continuous.
  optim::ObjectiveOptions objective = recon::default_fit_objective();
  objective.mesh_samples = 0;
  objective.weights.normal = 0;
  ad::Tape<float> tape;
  for (auto* p : c.model->parameters()) p->zero_grad();
  {
    tape.clear();
    const ad::Tensor<float> V = recon::predicted_vertices(*c.model, tape, c.batch, c.structure, c.base);
    Rng rng(1);
    tape.backward(optim::evaluate_objective(V, c.mesh, *c.target, objective, rng).total);
  }
  // The point branch is left out: its neighbour and cell maxima make it piecewise smooth on a
  // scale float cannot resolve (in double the directional derivative of point.ec1.weight agrees
  // with the gradient at steps of 1e-7 and is 4% off at 1e-5), and nn/ checks it in double.
  int checked = 0;
  for (auto* p : c.model->parameters()) {
    if (p->name != "head.weight" && p->name != "unet.enc1.weight" && p->name != "unet.dec0.weight" &&
        p->name != "attention.norm.gain" && p->name != "attention.q.weight")
      continue;
    ++checked;
    // Directional derivative along the gradient: analytic |g|, numeric by central differences
    // in float; the step moves the output vertices by ~1e-4 of the organ's size.
    const ad::Matrix<float> g = p->grad;
    const double norm = g.cast<double>().norm();
    REQUIRE(norm > 0);
    const ad::Matrix<float> w = p->value, u = (g.cast<double>() / norm).cast<float>();
    const float h = 1e-3f;
    p->value = w + h * u;
    const double plus = c.loss(tape, objective);
    p->value = w - h * u;
    const double minus = c.loss(tape, objective);
    p->value = w;
    const double numeric = (plus - minus) / (2.0 * h);
    INFO(p->name << ": analytic " << norm << ", numeric " << numeric);
    CHECK(numeric == doctest::Approx(norm).epsilon(0.01).scale(0));
    // And single entries: the largest gradient entry.
    Eigen::Index r = 0, col = 0;
    g.cwiseAbs().maxCoeff(&r, &col);
    p->value(r, col) = w(r, col) + h;
    const double plus1 = c.loss(tape, objective);
    p->value(r, col) = w(r, col) - h;
    const double minus1 = c.loss(tape, objective);
    p->value = w;
    INFO(p->name << "(" << r << "," << col << "): analytic " << g(r, col));
    CHECK((plus1 - minus1) / (2.0 * h) == doctest::Approx(g(r, col)).epsilon(0.05).scale(0));
  }
  CHECK(checked == 5);
}

TEST_CASE("stage 2: a non-leaf vertex tensor gives the same terms and vertex gradient as a leaf") {
  Stage2Case c;
  const optim::ObjectiveOptions objective = recon::default_fit_objective();  // with mesh samples
  ad::Tape<float> net_tape, leaf_tape;
  const ad::Tensor<float> V = recon::predicted_vertices(*c.model, net_tape, c.batch, c.structure, c.base);
  CHECK(V.tape().node(V.id()).leaf == nullptr);
  Rng rng_net(3), rng_leaf(3);
  const optim::ObjectiveTerms net = optim::evaluate_objective(V, c.mesh, *c.target, objective, rng_net);
  ad::Parameter<float> P("vertices", V.value());
  const optim::ObjectiveTerms leaf = optim::evaluate_objective(leaf_tape.leaf(P), c.mesh, *c.target, objective, rng_leaf);
  CHECK(net.total.item() == leaf.total.item());
  CHECK(net.chamfer.item() == leaf.chamfer.item());
  CHECK(net.edge.item() == leaf.edge.item());
  // The default fit objective's regularisers (the paper's Laplacian and normal terms are off).
  CHECK(net.laplacian_norm.item() == leaf.laplacian_norm.item());
  CHECK(net.normal_consistency.item() == leaf.normal_consistency.item());
  CHECK(net.laplacian.valid() == leaf.laplacian.valid());
  CHECK(net.normal.valid() == leaf.normal.valid());
  net_tape.backward(net.total, ad::LeafGradients::keep_on_tape);
  leaf_tape.backward(leaf.total);
  const ad::Matrix<float>& g = net_tape.node(V.id()).grad;
  REQUIRE(g.rows() == P.grad.rows());
  CHECK(std::memcmp(g.data(), P.grad.data(), sizeof(float) * g.size()) == 0);
}
