// Architecture hyperparameters of the paper's network (§2.3, METHOD.md §3) and their text form,
// which is what a model file stores to refuse weights of another architecture.
//
// Text form: one "key=value" per line, in the order of the fields below, starting with
// "format=pelvimesh-model/1". Lists are comma-separated. Parsing accepts exactly the keys it
// writes (any order); an unknown, missing or malformed key throws InputError naming it.
#pragma once

#include <string>
#include <vector>

#include "nn/layers/geo_conv.h"

namespace pm::nn {

enum class VertexConv { geo, pointwise };  // GeoConv, or the "1DConv" ablation

// Defaults: sized so that 500 epochs over 225 organs (112,500 forward + backward passes) take
// about 40 minutes on 2 cores, i.e. ~20 ms per sample (bench/bench_nn.cpp, nn/README.md).
struct ModelConfig {
  int num_organs = 4;        // width of the organ one-hot feature
  int k = 16;                // k-NN graph of the points
  int cells_per_axis = 8;    // attention key cells (point_batch.h)
  int point_width = 64;      // the two point EdgeConv layers
  int template_width = 64;   // template EdgeConv and attention model width
  int heads = 2;
  std::vector<int> unet_widths = {64, 96, 128};      // per template level, finest first
  std::vector<double> sigma_factor = {1.0, 1.0, 1.0};  // sigma_l / mean edge length of level l
  VertexConv conv = VertexConv::geo;
  GateMode gate = GateMode::single;
  double head_init_scale = 0.1;  // the head starts near a zero displacement

  int num_levels() const { return static_cast<int>(unet_widths.size()); }
};

// Throws InputError on an inconsistent configuration (sizes < 1, heads not dividing the width...).
void validate(const ModelConfig& c);

std::string to_string(const ModelConfig& c);
ModelConfig model_config_from_string(const std::string& text);

}  // namespace pm::nn
