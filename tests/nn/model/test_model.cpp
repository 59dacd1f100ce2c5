#include <doctest/doctest.h>

#include "autodiff/data_parallel.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>

#include "common/error.h"
#include "common/parallel.h"
#include "common/file_io.h"
#include "autodiff/param_file.h"
#include "nn/model/model_file.h"
#include "optim/optimizer.h"
#include "tests/nn/layers/layer_check.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

namespace {

// Cloud s: n points on an ellipsoid with semi-axes `axes` (canonical frame), outward normals.
void add_ellipsoid_cloud(nn::Batch& b, int n, const Eigen::RowVector3d& axes, int organ, Rng& rng) {
  const int begin = static_cast<int>(b.points.rows());
  b.points.conservativeResize(begin + n, 3);
  b.normals.conservativeResize(begin + n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::RowVector3d d(rng.normal(), rng.normal(), rng.normal());
    d.normalize();
    b.points.row(begin + i) = d.cwiseProduct(axes);
    b.normals.row(begin + i) = d.cwiseQuotient(axes).normalized();
  }
  if (b.cloud_offsets.empty()) b.cloud_offsets.push_back(0);
  b.cloud_offsets.push_back(begin + n);
  b.organ.push_back(organ);
}

nn::ModelConfig tiny_config() {
  nn::ModelConfig c;
  c.num_organs = 2;
  c.k = 3;
  c.cells_per_axis = 2;
  c.point_width = 3;
  c.template_width = 4;
  c.heads = 2;
  c.unet_widths = {3, 4};
  c.sigma_factor = {1.0, 1.5};
  return c;
}

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("pelvimesh_nn_") + name)).string();
}

}  // namespace

TEST_CASE("icosphere template: 2562 / 642 / 162 vertices, maps cover the levels") {
  const nn::TemplateHierarchy h = nn::icosphere_template();
  REQUIRE(h.levels.size() == 3);
  CHECK(h.levels[0].V.rows() == 2562);
  CHECK(h.levels[1].V.rows() == 642);
  CHECK(h.levels[2].V.rows() == 162);
  CHECK(h.levels[0].edges.rows() == 7680);
  CHECK(h.pool[0].size() == 642);
  CHECK(h.unpool[1].size() == 642);
  CHECK(h.pool[0][5].front() == 5);  // a coarse vertex pools its own fine copy first
  CHECK_THROWS_AS(nn::icosphere_template(2, 4), InputError);
}

TEST_CASE("model output shapes for a batch of 8 clouds of different sizes, both variants") {
  Rng rng(21);
  nn::Batch batch;
  for (int s = 0; s < 8; ++s) add_ellipsoid_cloud(batch, 40 + 13 * s, {1.0, 0.8 - 0.05 * s, 0.5}, s % 4, rng);
  nn::ModelConfig config;
  config.point_width = config.template_width = 8;
  config.unet_widths = {8, 8, 8};
  for (nn::VertexConv conv : {nn::VertexConv::geo, nn::VertexConv::pointwise}) {
    config.conv = conv;
    nn::Model<float> model(config, nn::icosphere_template(3, 3));
    ad::Tape<float> tape;
    const auto out = model.forward(tape, batch);
    CHECK(out.rows() == 8 * 642);
    CHECK(out.cols() == 3);
    CHECK(out.value().allFinite());
    // Each template copy depends only on its own cloud: sample 3 alone gives the same rows.
    nn::Batch one;
    Rng again(21);
    for (int s = 0; s < 8; ++s) {
      nn::Batch scratch;
      add_ellipsoid_cloud(s == 3 ? one : scratch, 40 + 13 * s, {1.0, 0.8 - 0.05 * s, 0.5}, s % 4, again);
    }
    ad::Tape<float> tape1;
    const auto alone = model.forward(tape1, one);
    CHECK((alone.value() - out.value().middleRows(3 * 642, 642)).cwiseAbs().maxCoeff() < 1e-5f);
  }
  // Both variants have the same parameters (names and shapes); 1DConv only drops the neighbourhood.
  config.conv = nn::VertexConv::geo;
  nn::Model<float> geo(config, nn::icosphere_template(3, 3));
  config.conv = nn::VertexConv::pointwise;
  nn::Model<float> pointwise(config, nn::icosphere_template(3, 3));
  CHECK(geo.parameter_count() == pointwise.parameter_count());
  CHECK(geo.parameters().front()->name == "point.ec1.weight");
  nn::Batch bad = batch;
  bad.organ[0] = 4;
  ad::Tape<float> tape;
  CHECK_THROWS_AS(geo.forward(tape, bad), InputError);
}

TEST_CASE("full model gradient check at a tiny size (icosphere levels 1 and 0, 2 clouds, 2 heads)") {
  Rng rng(22);
  nn::Batch batch;
  add_ellipsoid_cloud(batch, 6, {1.0, 0.7, 0.5}, 0, rng);
  add_ellipsoid_cloud(batch, 5, {0.6, 1.0, 0.4}, 1, rng);
  for (nn::VertexConv conv : {nn::VertexConv::geo, nn::VertexConv::pointwise}) {
    nn::ModelConfig c = tiny_config();
    c.conv = conv;
    nn::Model<double> model(c, nn::icosphere_template(1, 2), 5);
    // A non-zero start for every bias and norm shift, so no parameter is checked only at 0.
    Rng init(3);
    for (auto* p : model.parameters())
      if (p->value.rows() == 1) p->value += random_matrix(1, p->value.cols(), init, -0.1, 0.1);
    const nn::BatchStructure s = nn::prepare_batch(batch, c.k, c.cells_per_axis);
    GradCheckOptions o;
    o.rtol = 1e-5;
    o.atol = 1e-7;
    const auto r = layer_gradcheck([&](ad::Tape<double>& t, const std::vector<TensorD>&) {
      return model.forward(t, batch, s); }, model.parameters(), {}, o);
    INFO(r.where);
    CHECK(r.ok);
    CHECK(r.checked == model.parameter_count());
    MESSAGE("full-model gradient check: " << r.checked << " weights, max error " << r.max_error);
  }
}

TEST_CASE("point branch is permutation invariant: shuffling each cloud's points changes nothing") {
  Rng rng(23);
  nn::Batch batch;
  add_ellipsoid_cloud(batch, 120, {1.0, 0.7, 0.5}, 0, rng);
  add_ellipsoid_cloud(batch, 90, {0.5, 1.0, 0.6}, 2, rng);
  nn::ModelConfig c;
  c.point_width = c.template_width = 8;
  c.unet_widths = {8, 8, 8};
  nn::Model<double> model(c, nn::icosphere_template(3, 3));
  nn::Batch shuffled = batch;
  for (int s = 0; s < 2; ++s) {
    std::vector<int> perm(static_cast<std::size_t>(batch.cloud_offsets[s + 1] - batch.cloud_offsets[s]));
    std::iota(perm.begin(), perm.end(), batch.cloud_offsets[s]);
    for (std::size_t i = perm.size() - 1; i > 0; --i) std::swap(perm[i], perm[rng.below(i + 1)]);
    for (std::size_t i = 0; i < perm.size(); ++i) {
      shuffled.points.row(batch.cloud_offsets[s] + static_cast<int>(i)) = batch.points.row(perm[i]);
      shuffled.normals.row(batch.cloud_offsets[s] + static_cast<int>(i)) = batch.normals.row(perm[i]);
    }
  }
  CHECK((shuffled.points - batch.points).norm() > 1.0);
  ad::Tape<double> t1, t2;
  const ad::Matrix<double> a = model.forward(t1, batch).value(), b = model.forward(t2, shuffled).value();
  CHECK((a - b).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(a.cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("forward and backward give the same bytes on 1 and 2 threads") {
  Rng rng(25);
  nn::Batch batch;
  for (int s = 0; s < 3; ++s) add_ellipsoid_cloud(batch, 700 + 50 * s, {1.0, 0.6, 0.5}, s, rng);
  nn::Model<float> model(nn::ModelConfig{}, nn::icosphere_template(), 4);
  const nn::BatchStructure st = nn::prepare_batch(batch, 16, 8);
  auto run = [&](int threads) {
    ThreadLimit limit(threads);
    ad::Tape<float> tape;
    const auto out = model.forward(tape, batch, st);
    for (auto* p : model.parameters()) p->zero_grad();
    tape.backward(ad::mean(ad::square(out)));
    std::vector<ad::Matrix<float>> result{out.value()};
    for (auto* p : model.parameters()) result.push_back(p->grad);
    return result;
  };
  const auto one = run(1), two = run(2);
  for (std::size_t k = 0; k < one.size(); ++k)
    CHECK(std::memcmp(one[k].data(), two[k].data(), sizeof(float) * one[k].size()) == 0);
}

TEST_CASE("predict (forward only, the tape compacted between stages) gives forward's bytes") {
  Rng rng(26);
  nn::Batch batch;
  for (int s = 0; s < 2; ++s) add_ellipsoid_cloud(batch, 600 + 50 * s, {1.0, 0.7, 0.5}, s, rng);
  for (nn::VertexConv conv : {nn::VertexConv::geo, nn::VertexConv::pointwise}) {
    nn::ModelConfig c;
    c.conv = conv;
    nn::Model<float> model(c, nn::icosphere_template(), 4);
    const nn::BatchStructure st = nn::prepare_batch(batch, 16, 8);
    ad::Tape<float> recorded;
    const ad::Matrix<float> expected = model.forward(recorded, batch, st).value();
    const ad::Matrix<float> predicted = model.predict(batch, st);
    REQUIRE(predicted.rows() == expected.rows());
    REQUIRE(predicted.cols() == expected.cols());
    CHECK(std::memcmp(predicted.data(), expected.data(), sizeof(float) * expected.size()) == 0);
  }
}

TEST_CASE("save and load: bit-exact round trip; another architecture or a damaged file fails clearly") {
  nn::ModelConfig c;
  c.point_width = c.template_width = 8;
  c.unet_widths = {8, 12, 16};
  nn::Model<float> model(c, nn::icosphere_template(3, 3), 1);
  const std::string path = temp_path("model.pmw");
  nn::save_model(path, model);
  const nn::ModelConfig read = nn::read_model_config(path);
  CHECK(nn::to_string(read) == nn::to_string(c));
  nn::Model<float> other(read, nn::icosphere_template(3, 3), 99);  // different initial weights
  CHECK(other.parameters()[0]->value != model.parameters()[0]->value);
  nn::load_model_weights(path, other);
  const auto pa = model.parameters(), pb = other.parameters();
  for (std::size_t k = 0; k < pa.size(); ++k) {
    CHECK(pa[k]->name == pb[k]->name);
    CHECK(std::memcmp(pa[k]->value.data(), pb[k]->value.data(), sizeof(float) * pa[k]->value.size()) == 0);
  }
  // Another architecture: the message names the file and the differing keys.
  nn::ModelConfig c2 = c;
  c2.conv = nn::VertexConv::pointwise;
  c2.unet_widths = {8, 12, 24};
  nn::Model<float> wrong(c2, nn::icosphere_template(3, 3));
  try {
    nn::load_model_weights(path, wrong);
    FAIL("expected a FileError");
  } catch (const FileError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find(path) != std::string::npos);
    CHECK(m.find("saved for architecture {unet_widths=8,12,16, conv=geo}, expected {unet_widths=8,12,24, conv=pointwise}") !=
          std::string::npos);
  }
  // A damaged byte: the checksum catches it.
  Bytes bytes = read_file(path);
  bytes[bytes.size() / 2] ^= 0x5a;
  const std::string damaged = temp_path("damaged.pmw");
  write_file_atomic(damaged, bytes);
  CHECK_THROWS_AS(nn::load_model_weights(damaged, other), FileError);
  // Metadata that is not a model config.
  const std::string foreign = temp_path("foreign.pmw");
  ad::save_parameters<float>(foreign, {pa[0]}, "hello=1");
  CHECK_THROWS_WITH_AS(nn::read_model_config(foreign), doctest::Contains("not a pelvimesh model file"), FileError);
  CHECK_THROWS_AS(nn::model_config_from_string(nn::to_string(c) + "extra=1\n"), InputError);
  std::filesystem::remove(path);
  std::filesystem::remove(damaged);
  std::filesystem::remove(foreign);
}

TEST_CASE("the full model overfits one case: sphere template to an ellipsoid, loss falls 100x") {
  Rng rng(24);
  const Eigen::RowVector3d axes(1.0, 0.7, 0.5);
  nn::Batch batch;
  add_ellipsoid_cloud(batch, 2048, axes, 1, rng);
  const nn::ModelConfig c;  // the default model on the default template (icosphere 4 / 3 / 2)
  nn::Model<float> model(c, nn::icosphere_template(), 3);
  // Target: the radial map of the unit sphere onto the ellipsoid, d = diag(axes) v - v.
  const geo::MatX3d& V = model.hierarchy().levels[0].V;
  const ad::Matrix<float> target = (V.array().rowwise() * (axes.array() - 1.0)).cast<float>();
  const nn::BatchStructure s = nn::prepare_batch(batch, c.k, c.cells_per_axis);
  optim::AdamOptions ao;
  ao.lr = 3e-3;
  optim::Adam<float> adam(model.parameters(), ao);
  ad::Tape<float> tape;
  float first = 0, last = 0;
  const int max_steps = 400;
  int step = 0;
  for (; step < max_steps; ++step) {
    tape.clear();
    const auto loss = ad::mean(ad::square(model.forward(tape, batch, s) - tape.constant(target)));
    adam.zero_grad();
    tape.backward(loss);
    adam.step();
    last = loss.item();
    if (step == 0) first = last;
    if (last < first / 100) break;
  }
  MESSAGE("overfit: loss " << first << " -> " << last << " in " << step + 1 << " Adam steps");
  CHECK(last < first / 100);
}

TEST_CASE("two samples on two tapes in parallel give the gradient of one pass after the other") {
  Rng rng(26);
  std::vector<nn::Batch> samples(2);
  add_ellipsoid_cloud(samples[0], 600, {1.0, 0.6, 0.5}, 0, rng);
  add_ellipsoid_cloud(samples[1], 500, {0.5, 1.0, 0.7}, 3, rng);
  nn::ModelConfig c;
  c.point_width = c.template_width = 16;
  c.unet_widths = {16, 24, 32};
  nn::Model<float> model(c, nn::icosphere_template(), 6);
  std::vector<nn::BatchStructure> st;
  for (const auto& b : samples) st.push_back(nn::prepare_batch(b, c.k, c.cells_per_axis));
  auto loss = [&](ad::Tape<float>& t, int i) { return ad::mean(ad::square(model.forward(t, samples[i], st[i]))); };
  for (auto* p : model.parameters()) p->zero_grad();
  ad::Tape<float> tape;
  for (int i = 0; i < 2; ++i) {
    tape.clear();
    tape.backward(loss(tape, i));
  }
  std::vector<ad::Matrix<float>> sequential;
  for (auto* p : model.parameters()) sequential.push_back(p->grad);
  for (auto* p : model.parameters()) p->zero_grad();
  ThreadLimit limit(2);
  ad::DataParallel<float> dp(model.parameters());
  dp.accumulate(2, loss);
  const auto params = model.parameters();
  for (std::size_t k = 0; k < params.size(); ++k) {
    INFO(params[k]->name);
    CHECK(std::memcmp(params[k]->grad.data(), sequential[k].data(), sizeof(float) * sequential[k].size()) == 0);
  }
}

TEST_CASE("model files carry info lines beside the architecture; malformed info is refused") {
  nn::ModelConfig c;
  c.point_width = c.template_width = 8;
  c.unet_widths = {8, 12, 16};
  nn::Model<float> model(c, nn::icosphere_template(3, 3), 1);
  const std::string path = temp_path("info.pmw");
  const nn::ModelInfo info = {{"organs", "bladder,uterus"}, {"provenance", "pelvimesh train x --seed 3"}};
  nn::save_model(path, model, info);
  CHECK(nn::read_model_info(path) == info);
  CHECK(nn::to_string(nn::read_model_config(path)) == nn::to_string(c));  // the info is not architecture
  nn::Model<float> other(c, nn::icosphere_template(3, 3), 5);
  nn::load_model_weights(path, other);
  CHECK(other.parameters()[0]->value == model.parameters()[0]->value);
  CHECK_THROWS_AS(nn::save_model(path, model, {{"Bad Key", "x"}}), InputError);
  CHECK_THROWS_AS(nn::save_model(path, model, {{"name", "two\nlines"}}), InputError);
  CHECK_THROWS_AS(nn::save_model(path, model, info, Overwrite::refuse), FileError);
  CHECK(nn::read_model_info(path) == info);  // the refused writes left the file alone
  std::filesystem::remove(path);
}
