#include "tests/support/untrained_model.h"

#include "nn/model/model.h"
#include "nn/model/template_hierarchy.h"
#include "recon/hot_start.h"

namespace pm::test {

void write_untrained_model(const std::string& path, const UntrainedModel& spec) {
  nn::ModelConfig config;
  config.num_organs = 4;
  config.point_width = config.template_width = 8;
  config.unet_widths = {8, 12, 16};
  nn::Model<float> net(config, nn::icosphere_template(spec.template_level, 3), spec.seed);
  recon::TrainedModelInfo info;
  info.organs = {"bladder", "uterus", "rectum"};
  info.base = recon::HotStartBase::ellipsoid;
  info.points = spec.points;
  info.template_level = spec.template_level;
  info.name = spec.name;
  info.version = spec.version;
  info.provenance = "tests/support/untrained_model.cpp";
  recon::save_trained_model(path, net, info);
}

}  // namespace pm::test
