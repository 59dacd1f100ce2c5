// A small untrained hot-start model written as a model file, for the tests of everything that
// loads one (reconstruct, demo, evaluate): the bundled model's architecture at tiny widths (point
// and template features 8, U-Net 8-12-16), random weights from `seed`.
#pragma once

#include <cstdint>
#include <string>

namespace pm::test {

struct UntrainedModel {
  int template_level = 4;  // icosphere level of the template (3 levels of the hierarchy)
  int points = 512;        // input points per organ
  std::uint64_t seed = 3;  // of the weights
  std::string name = "untrained";
  std::string version = "test";
};

// Writes the model (organs bladder, uterus, rectum and the unknown slot; ellipsoid base) to `path`.
void write_untrained_model(const std::string& path, const UntrainedModel& spec = {});

}  // namespace pm::test
