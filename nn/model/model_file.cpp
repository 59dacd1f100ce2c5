#include "nn/model/model_file.h"

#include <sstream>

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

}  // namespace

template <class T>
void save_model(const std::string& path, Model<T>& model) {
  const auto params = model.parameters();
  const std::vector<const ad::Parameter<T>*> views(params.begin(), params.end());
  ad::save_parameters<T>(path, views, to_string(model.config()));
}

ModelConfig read_model_config(const std::string& path) {
  const ad::ParameterFile file = ad::read_parameter_file(path);
  try {
    return model_config_from_string(file.metadata);
  } catch (const InputError& e) {
    throw FileError(path, std::string("not a pelvimesh model file (") + e.what() + ")");
  }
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

template void save_model(const std::string&, Model<float>&);
template void save_model(const std::string&, Model<double>&);
template void load_model_weights(const std::string&, Model<float>&);
template void load_model_weights(const std::string&, Model<double>&);

}  // namespace pm::nn
