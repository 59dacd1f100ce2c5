// Saving and loading a model: ad::save_parameters' versioned, checksummed file with the
// architecture (to_string(ModelConfig), model_config.h) as its metadata and the weights by name.
//
// load_model_weights refuses a file of another architecture before touching any weight:
//   "model.pmw: model file was saved for architecture {A}, expected {B}" (FileError), with
// A and B the differing keys; a damaged or foreign file fails in ad::read_parameter_file with a
// FileError naming the file and the problem (checksum, truncation, magic, version).
// The template hierarchy is not stored: it is rebuilt from the library (icosphere levels).
#pragma once

#include <string>

#include "nn/model/model.h"

namespace pm::nn {

template <class T>
void save_model(const std::string& path, Model<T>& model);

// The architecture stored in a model file.
ModelConfig read_model_config(const std::string& path);

// Loads the weights of `path` into `model`, whose architecture must match the file's exactly.
template <class T>
void load_model_weights(const std::string& path, Model<T>& model);

}  // namespace pm::nn
