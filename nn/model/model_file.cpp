#include "nn/model/model_file.h"

#include <algorithm>
#include <sstream>
#include <string_view>

#include "autodiff/param_file.h"
#include "common/error.h"

namespace pm::nn {

namespace {

// The key=value lines of `a` absent from `b`, joined by ", " (the keys that differ).
std::string differing_lines(const std::string& a, const std::string& b) {
  std::vector<std::string> lines_b;
  std::stringstream sb(b);
  for (std::string line; std::getline(sb, line);) lines_b.push_back(line);
  std::string out;
  std::stringstream sa(a);
  for (std::string line; std::getline(sa, line);)
    if (std::find(lines_b.begin(), lines_b.end(), line) == lines_b.end()) out += (out.empty() ? "" : ", ") + line;
  return out;
}

constexpr std::string_view info_prefix = "info.";

// The metadata split into the architecture's lines and the info pairs.
std::pair<std::string, ModelInfo> split_metadata(const std::string& metadata) {
  std::string architecture;
  ModelInfo info;
  std::stringstream s(metadata);
  for (std::string line; std::getline(s, line);) {
    if (line.starts_with(info_prefix)) {
      const std::size_t eq = line.find('=');
      if (eq != std::string::npos)
        info.emplace_back(line.substr(info_prefix.size(), eq - info_prefix.size()), line.substr(eq + 1));
      continue;
    }
    architecture += line + "\n";
  }
  return {architecture, info};
}

}  // namespace

template <class T>
void save_model(const std::string& path, Model<T>& model, const ModelInfo& info, Overwrite overwrite) {
  std::string metadata = to_string(model.config());
  if (!metadata.empty() && metadata.back() != '\n') metadata += '\n';
  for (const auto& [key, value] : info) {
    const bool key_ok = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    });
    if (!key_ok) throw InputError("model info: malformed key '" + key + "' (expected [a-z0-9_]+)");
    if (value.find('\n') != std::string::npos || value.find('\r') != std::string::npos)
      throw InputError("model info: the value of '" + key + "' holds a newline");
    metadata += std::string(info_prefix) + key + "=" + value + "\n";
  }
  const auto params = model.parameters();
  const std::vector<const ad::Parameter<T>*> views(params.begin(), params.end());
  ad::save_parameters<T>(path, views, metadata, overwrite);
}

ModelConfig read_model_config(const std::string& path) {
  const ad::ParameterFile file = ad::read_parameter_file(path);
  try {
    return model_config_from_string(split_metadata(file.metadata).first);
  } catch (const InputError& e) {
    throw FileError(path, std::string("not a pelvimesh model file (") + e.what() + ")");
  }
}

ModelInfo read_model_info(const std::string& path) {
  return split_metadata(ad::read_parameter_file(path).metadata).second;
}

template <class T>
void load_model_weights(const std::string& path, Model<T>& model) {
  const std::string expected = to_string(model.config());
  const std::string stored = to_string(read_model_config(path));
  if (stored != expected)
    throw FileError(path, "model file was saved for architecture {" + differing_lines(stored, expected) +
                              "}, expected {" + differing_lines(expected, stored) + "}");
  ad::load_parameters<T>(path, model.parameters());
}

template void save_model(const std::string&, Model<float>&, const ModelInfo&, Overwrite);
template void save_model(const std::string&, Model<double>&, const ModelInfo&, Overwrite);
template void load_model_weights(const std::string&, Model<float>&);
template void load_model_weights(const std::string&, Model<double>&);

}  // namespace pm::nn
