// Test fixture for the evaluation: a small manifest written to a temporary folder — one label map
// holding two ellipsoidal "organs" (label 1 with its true surface, label 2 without) and a row for
// a label that is absent — and a tiny untrained model (recon/hot_start.h) for the network rows.
// The model is not trained: the tests check the pipeline (rows, caching, statistics), not quality.
#pragma once

#include <filesystem>
#include <string>

#include "recon/evaluate/methods.h"

namespace pm::test {

struct EvalFixture {
  std::filesystem::path dir;
  std::string manifest;  // mask,label,organ,truth_surface
  std::string model;     // a tiny model file, organs bladder/uterus/rectum, template level 3
  explicit EvalFixture(const std::string& name);
  ~EvalFixture();
};

// Options that make every method quick (few iterations, few samples, level 3 template).
eval::MethodOptions quick_method_options();

}  // namespace pm::test
