#include "nn/model/model_config.h"

#include <charconv>
#include <sstream>

#include "common/error.h"

namespace pm::nn {

namespace {

constexpr const char* format_tag = "pelvimesh-model/1";

template <class V>
std::string join(const std::vector<V>& v) {
  std::ostringstream s;
  s.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
  return s.str();
}

int parse_int(const std::string& key, const std::string& v) {
  int x = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || end != v.data() + v.size()) throw InputError("model config: " + key + "=" + v + " is not an integer");
  return x;
}

double parse_double(const std::string& key, const std::string& v) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (v.empty() || used != v.size()) throw InputError("model config: " + key + "=" + v + " is not a number");
  return x;
}

template <class F>
auto parse_list(const std::string& key, const std::string& v, F parse) {
  std::vector<decltype(parse(key, v))> out;
  std::stringstream s(v);
  for (std::string item; std::getline(s, item, ',');) out.push_back(parse(key, item));
  return out;
}

}  // namespace

void validate(const ModelConfig& c) {
  auto positive = [](int v, const char* what) {
    if (v < 1) throw InputError(std::string("model config: ") + what + " must be >= 1");
  };
  positive(c.num_organs, "num_organs");
  positive(c.k, "k");
  positive(c.cells_per_axis, "cells_per_axis");
  positive(c.point_width, "point_width");
  positive(c.template_width, "template_width");
  positive(c.heads, "heads");
  if (c.template_width % c.heads) throw InputError("model config: heads must divide template_width");
  if (c.unet_widths.empty()) throw InputError("model config: unet_widths is empty");
  for (int w : c.unet_widths) positive(w, "every U-Net width");
  if (c.sigma_factor.size() != c.unet_widths.size()) throw InputError("model config: one sigma factor per level expected");
  for (double s : c.sigma_factor)
    if (!(s > 0)) throw InputError("model config: sigma factors must be > 0");
}

std::string to_string(const ModelConfig& c) {
  std::ostringstream s;
  s.precision(17);
  s << "format=" << format_tag << "\n"
    << "num_organs=" << c.num_organs << "\n"
    << "k=" << c.k << "\n"
    << "cells_per_axis=" << c.cells_per_axis << "\n"
    << "point_width=" << c.point_width << "\n"
    << "template_width=" << c.template_width << "\n"
    << "heads=" << c.heads << "\n"
    << "unet_widths=" << join(c.unet_widths) << "\n"
    << "sigma_factor=" << join(c.sigma_factor) << "\n"
    << "conv=" << (c.conv == VertexConv::geo ? "geo" : "pointwise") << "\n"
    << "gate=" << (c.gate == GateMode::single ? "single" : "squared") << "\n"
    << "head_init_scale=" << c.head_init_scale << "\n";
  return s.str();
}

ModelConfig model_config_from_string(const std::string& text) {
  ModelConfig c;
  std::vector<std::string> seen;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) {
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) throw InputError("model config: line '" + line + "' is not key=value");
    const std::string key = line.substr(0, eq), v = line.substr(eq + 1);
    for (const auto& k : seen)
      if (k == key) throw InputError("model config: key " + key + " appears twice");
    seen.push_back(key);
    if (key == "format") {
      if (v != format_tag) throw InputError("model config: format " + v + ", expected " + format_tag);
    } else if (key == "num_organs") c.num_organs = parse_int(key, v);
    else if (key == "k") c.k = parse_int(key, v);
    else if (key == "cells_per_axis") c.cells_per_axis = parse_int(key, v);
    else if (key == "point_width") c.point_width = parse_int(key, v);
    else if (key == "template_width") c.template_width = parse_int(key, v);
    else if (key == "heads") c.heads = parse_int(key, v);
    else if (key == "unet_widths") c.unet_widths = parse_list(key, v, parse_int);
    else if (key == "sigma_factor") c.sigma_factor = parse_list(key, v, parse_double);
    else if (key == "conv") {
      if (v != "geo" && v != "pointwise") throw InputError("model config: conv=" + v + " is not geo or pointwise");
      c.conv = v == "geo" ? VertexConv::geo : VertexConv::pointwise;
    } else if (key == "gate") {
      if (v != "single" && v != "squared") throw InputError("model config: gate=" + v + " is not single or squared");
      c.gate = v == "single" ? GateMode::single : GateMode::squared;
    } else if (key == "head_init_scale") c.head_init_scale = parse_double(key, v);
    else throw InputError("model config: unknown key " + key);
  }
  if (seen.size() != 12) throw InputError("model config: " + std::to_string(seen.size()) + " keys, expected 12");
  validate(c);
  return c;
}

}  // namespace pm::nn
