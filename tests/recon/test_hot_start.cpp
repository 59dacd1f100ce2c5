#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>

#include "autodiff/param_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "geometry/icosphere.h"
#include "nn/model/model_file.h"
#include "recon/fit.h"
#include "recon/hot_start.h"
#include "recon/template_start.h"
#include "tests/support/sagittal.h"

using namespace pm;

namespace {

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("pelvimesh_hot_start_") + name)).string();
}

nn::ModelConfig tiny_config(int organs) {
  nn::ModelConfig c;
  c.num_organs = organs + 1;
  c.point_width = c.template_width = 8;
  c.unet_widths = {8, 12, 16};
  c.head_init_scale = 1.0;  // a visible displacement
  return c;
}

recon::OrganInput ellipsoid_input(int points = 400) {
  geo::Mesh e = geo::icosphere(4);
  e.V.col(0) *= 30;
  e.V.col(1) *= 18;
  e.V.col(2) *= 14;
  recon::OrganInputOptions o;
  o.points = points;
  return recon::make_organ_input(test::sagittal_mask(e, 5.0, 1.0, 6.0, 1), "ellipsoid", o);
}

recon::TrainedModelInfo tiny_info() {
  recon::TrainedModelInfo info;
  info.organs = {"bladder", "uterus", "rectum"};
  info.base = recon::HotStartBase::ellipsoid;
  info.points = 400;
  info.template_level = 3;
  info.name = "tiny";
  info.version = "test";
  info.provenance = "tests/recon/test_hot_start.cpp";
  return info;
}

}  // namespace

TEST_CASE("trained model: save and load round trip, organ slots with an unknown slot, checksum") {
  nn::Model<float> model(tiny_config(3), nn::icosphere_template(3, 3), 7);
  const std::string path = temp_path("model.pmw");
  recon::save_trained_model(path, model, tiny_info());
  recon::TrainedModel loaded = recon::load_trained_model(path);
  CHECK(loaded.organs == std::vector<std::string>{"bladder", "uterus", "rectum"});
  CHECK(loaded.base == recon::HotStartBase::ellipsoid);
  CHECK(loaded.points == 400);
  CHECK(loaded.template_level == 3);
  CHECK(loaded.name == "tiny");
  CHECK(loaded.provenance == "tests/recon/test_hot_start.cpp");
  CHECK(loaded.checksum.size() == 16);
  CHECK(recon::load_trained_model(path).checksum == loaded.checksum);
  CHECK(recon::organ_slot(loaded, "uterus") == 1);
  CHECK(recon::organ_slot(loaded, "Rectum") == 2);
  CHECK(recon::organ_slot(loaded, "spleen") == recon::unknown_slot(loaded));
  CHECK(recon::unknown_slot(loaded) == 3);
  CHECK(loaded.input_options(5).points == 400);
  CHECK(loaded.input_options().surface.method == recon::default_fit_target);
  // The loaded model predicts the same bytes as the one saved.
  const recon::OrganInput input = ellipsoid_input();
  recon::TrainedModel original;
  original.model = std::make_unique<nn::Model<float>>(tiny_config(3), nn::icosphere_template(3, 3), 7);
  original.organs = loaded.organs;
  original.base = loaded.base;
  const geo::MatX3d a = recon::predict_canonical(original, input, 0);
  const geo::MatX3d b = recon::predict_canonical(loaded, input, 0);
  CHECK(a == b);
  // The slot matters, and an out-of-range slot is refused.
  CHECK(recon::predict_canonical(loaded, input, 3) != b);
  CHECK_THROWS_AS(recon::predict_canonical(loaded, input, 4), InputError);
  CHECK_THROWS_AS(recon::predict_canonical(loaded, input, -1), InputError);
  std::filesystem::remove(path);
}

TEST_CASE("trained model: a missing, damaged, untrained or mismatched file fails naming it") {
  nn::Model<float> model(tiny_config(3), nn::icosphere_template(3, 3), 7);
  const std::string path = temp_path("bad.pmw");
  auto fails_naming_file = [&](const std::string& file, const char* what) {
    try {
      (void)recon::load_trained_model(file);
      FAIL("expected a FileError");
    } catch (const FileError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(file) != std::string::npos);
      CHECK(std::string(e.what()).find(what) != std::string::npos);
    }
  };
  fails_naming_file(temp_path("missing.pmw"), "");
  nn::save_model(path, model);  // a model file without the trained-model info
  fails_naming_file(path, "not a trained pelvimesh model");
  recon::save_trained_model(path, model, tiny_info());
  Bytes bytes = read_file(path);
  bytes[bytes.size() / 3] ^= 0x21;
  write_file_atomic(path, bytes);
  fails_naming_file(path, "checksum");
  // Another architecture: the stored architecture and info, but one parameter missing.
  auto params = model.parameters();
  const std::vector<const ad::Parameter<float>*> some(params.begin() + 1, params.end());
  std::string metadata = nn::to_string(model.config());
  for (const auto& line : {"organs=bladder,uterus,rectum", "base=sphere", "points=400", "surface=slice_interpolation",
                           "template_level=3", "name=x", "version=x", "provenance=x"})
    metadata += std::string("\ninfo.") + line;
  ad::save_parameters<float>(path, some, metadata);
  fails_naming_file(path, "missing parameter");
  // Saving refuses an organ list that does not fit the model.
  recon::TrainedModelInfo two = tiny_info();
  two.organs = {"bladder", "uterus"};
  CHECK_THROWS_AS(recon::save_trained_model(path, model, two), InputError);
  recon::TrainedModelInfo reserved = tiny_info();
  reserved.organs = {"bladder", "unknown", "rectum"};
  CHECK_THROWS_AS(recon::save_trained_model(path, model, reserved), InputError);
  std::filesystem::remove(path);
}

TEST_CASE("hot start: base + displacement in the fit's canonical frame, deterministic, a valid fit start") {
  recon::TrainedModel tm;
  tm.model = std::make_unique<nn::Model<float>>(tiny_config(3), nn::icosphere_template(3, 3), 11);
  tm.organs = {"bladder", "uterus", "rectum"};
  tm.base = recon::HotStartBase::ellipsoid;
  const recon::OrganInput input = ellipsoid_input();
  geo::MatX3d one, two;
  {
    ThreadLimit limit(1);
    one = recon::predict_canonical(tm, input, 1);
  }
  {
    ThreadLimit limit(2);
    two = recon::predict_canonical(tm, input, 1);
  }
  CHECK(std::memcmp(one.data(), two.data(), sizeof(double) * one.size()) == 0);
  // The prediction is the base plus the network's displacement: a zero head gives the base.
  for (auto* p : tm.model->parameters())
    if (p->name.rfind("head.", 0) == 0) p->value.setZero();
  const geo::MatX3d sphere = tm.model->hierarchy().levels.front().V;
  const geo::MatX3d base = recon::ellipsoid_start(sphere, input.points);
  CHECK((recon::predict_canonical(tm, input, 1) - base).cwiseAbs().maxCoeff() < 1e-6);
  tm.base = recon::HotStartBase::sphere;
  CHECK((recon::predict_canonical(tm, input, 1) - sphere).cwiseAbs().maxCoeff() < 1e-6);
  // fit_template from the prediction works in the same frame: with 0 iterations it returns it.
  tm.base = recon::HotStartBase::ellipsoid;
  const geo::MatX3d start = recon::predict_canonical(tm, input, 1);
  recon::FitOptions options;
  options.template_level = 3;
  options.iterations = 0;
  options.untangle = false;
  const recon::FitResult fit = recon::fit_template(input.initial.mesh, options, &input.initial.mask, &start);
  CHECK(fit.frame.center == input.frame.center);
  CHECK(fit.frame.scale == input.frame.scale);
  CHECK((fit.canonical.V - start).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((fit.mesh.V - input.frame.to_world(start)).cwiseAbs().maxCoeff() < 1e-4);
}
