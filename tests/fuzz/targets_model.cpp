// Fuzz targets for the parameter files (autodiff/param_file.h) and the model architecture text
// they carry (nn/model/model_config.h).
#include "autodiff/param_file.h"
#include "common/error.h"
#include "nn/model/model_config.h"
#include "tests/fuzz/fuzz_target.h"

PELVIMESH_FUZZ_TARGET(param_file) {
  pm::ad::ParameterFile file;
  try {
    file = pm::ad::decode_parameter_file(pm::Bytes(data, data + size), "fuzz");
  } catch (const pm::InputError&) {
    return false;
  }
  std::size_t values = 0;
  for (const auto& t : file.tensors) values += static_cast<std::size_t>(t.value.size());
  pm::fuzz::require(values * 4 <= size, "a parameter file holds no more values than its bytes");
  return true;
}

PELVIMESH_FUZZ_TARGET(model_config) {
  // The metadata of a model file is text; a whole parameter file is tried first, then the bytes
  // as the text itself.
  std::string text;
  try {
    text = pm::ad::decode_parameter_file(pm::Bytes(data, data + size), "fuzz").metadata;
  } catch (const pm::InputError&) {
    text.assign(reinterpret_cast<const char*>(data), size);
  }
  pm::nn::ModelConfig config;
  try {
    config = pm::nn::model_config_from_string(text);
  } catch (const pm::InputError&) {
    return false;
  }
  const std::string canonical = pm::nn::to_string(config);
  pm::fuzz::require(pm::nn::to_string(pm::nn::model_config_from_string(canonical)) == canonical,
                    "a model config's text form reads back to itself");
  return true;
}
