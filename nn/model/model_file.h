// Saving and loading a model: ad::save_parameters' versioned, checksummed file with the
// architecture (to_string(ModelConfig), model_config.h) as its metadata and the weights by name.
//
// load_model_weights refuses a file of another architecture before touching any weight:
//   "model.pmw: model file was saved for architecture {A}, expected {B}" (FileError), with
// A and B the differing keys; a damaged or foreign file fails in ad::read_parameter_file with a
// FileError naming the file and the problem (checksum, truncation, magic, version).
// The template hierarchy is not stored: it is rebuilt from the library (icosphere levels).
//
// Info: free facts stored beside the architecture (a trained model's organ list, output
// parameterisation, provenance: recon/hot_start.h), as "info.<key>=<value>" lines after the
// architecture's lines; keys are [a-z0-9_]+, values hold no newline. They are not part of the
// architecture (read_model_config ignores them). Nothing time-dependent belongs there: the same
// training gives the same file bytes.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "common/file_io.h"
#include "nn/model/model.h"

namespace pm::nn {

using ModelInfo = std::vector<std::pair<std::string, std::string>>;

// Throws InputError for a malformed info key or a value with a newline (nothing is written).
template <class T>
void save_model(const std::string& path, Model<T>& model, const ModelInfo& info = {},
                Overwrite overwrite = Overwrite::allow);

// The info lines stored in a model file, in file order (empty for a file saved without).
ModelInfo read_model_info(const std::string& path);

// The architecture stored in a model file.
ModelConfig read_model_config(const std::string& path);

// Loads the weights of `path` into `model`, whose architecture must match the file's exactly.
template <class T>
void load_model_weights(const std::string& path, Model<T>& model);

}  // namespace pm::nn
