#include "recon/train/checkpoint.h"

#include <map>

#include "autodiff/param_file.h"
#include "common/error.h"
#include "common/json.h"

namespace pm::recon::train {

namespace {

constexpr const char* format = "pelvimesh-checkpoint/1";

Json record_json(const EpochRecord& r) {
  Json j = Json::object();
  j["stage"] = r.stage;
  j["epoch"] = r.epoch;
  j["train_loss"] = r.train_loss;
  j["lr"] = r.lr;
  j["val_pseudo_mm"] = r.val_pseudo_mm;
  j["val_truth_mm"] = r.val_truth_mm;
  j["val_objective"] = r.val_objective;
  j["best"] = r.best;
  j["seconds"] = r.seconds;
  j["samples_per_second"] = r.samples_per_second;
  return j;
}

EpochRecord record_from(const Json& j) {
  EpochRecord r;
  r.stage = static_cast<int>(j.at("stage").as_int());
  r.epoch = static_cast<int>(j.at("epoch").as_int());
  r.train_loss = j.at("train_loss").as_number();
  r.lr = j.at("lr").as_number();
  r.val_pseudo_mm = j.at("val_pseudo_mm").as_number();
  r.val_truth_mm = j.at("val_truth_mm").as_number();
  r.val_objective = j.at("val_objective").as_number();
  r.best = j.at("best").as_bool();
  r.seconds = j.at("seconds").as_number();
  r.samples_per_second = j.at("samples_per_second").as_number();
  return r;
}

}  // namespace

void save_checkpoint(const std::string& path, const std::vector<std::string>& names, const Checkpoint& c) {
  PELVIMESH_ASSERT(c.weights.size() == names.size() && c.adam_m.size() == names.size() && c.adam_v.size() == names.size());
  PELVIMESH_ASSERT(c.best.empty() || c.best.size() == names.size());
  std::vector<ad::Parameter<float>> tensors;
  tensors.reserve(4 * names.size());
  for (std::size_t k = 0; k < names.size(); ++k) {
    tensors.emplace_back("model/" + names[k], c.weights[k]);
    tensors.emplace_back("adam_m/" + names[k], c.adam_m[k]);
    tensors.emplace_back("adam_v/" + names[k], c.adam_v[k]);
    if (!c.best.empty()) tensors.emplace_back("best/" + names[k], c.best[k]);
  }
  std::vector<const ad::Parameter<float>*> views;
  for (const auto& t : tensors) views.push_back(&t);
  Json meta = Json::object();
  meta["format"] = format;
  meta["recipe_key"] = c.recipe_key;
  meta["stage_index"] = c.stage_index;
  meta["epochs_done"] = c.epochs_done;
  meta["adam_steps"] = c.adam_steps;
  meta["has_best"] = !c.best.empty();
  meta["best_score"] = c.best_score;
  meta["best_stage"] = c.best_stage;
  meta["best_epoch"] = c.best_epoch;
  Json log = Json::array();
  for (const auto& r : c.log) log.push_back(record_json(r));
  meta["log"] = log;
  ad::save_parameters<float>(path, views, meta.dump());
}

Checkpoint load_checkpoint(const std::string& path, const std::vector<std::string>& names) {
  const ad::ParameterFile file = ad::read_parameter_file(path);
  Checkpoint c;
  bool has_best = false;
  try {
    const Json meta = Json::parse(file.metadata, path);
    if (!meta.is_object() || !meta.find("format") || meta.at("format").as_string() != format)
      throw FileError(path, "not a pelvimesh training checkpoint");
    c.recipe_key = meta.at("recipe_key").as_string();
    c.stage_index = static_cast<int>(meta.at("stage_index").as_int());
    c.epochs_done = static_cast<int>(meta.at("epochs_done").as_int());
    c.adam_steps = static_cast<long>(meta.at("adam_steps").as_int());
    has_best = meta.at("has_best").as_bool();
    c.best_score = meta.at("best_score").as_number();
    c.best_stage = static_cast<int>(meta.at("best_stage").as_int());
    c.best_epoch = static_cast<int>(meta.at("best_epoch").as_int());
    for (const Json& r : meta.at("log").elements()) c.log.push_back(record_from(r));
  } catch (const FileError&) {
    throw;
  } catch (const InputError& e) {
    throw FileError(path, std::string("not a pelvimesh training checkpoint (") + e.what() + ")");
  }
  std::map<std::string, const ad::NamedTensor*> by_name;
  for (const auto& t : file.tensors) by_name[t.name] = &t;
  auto get = [&](const std::string& name) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) throw FileError(path, "checkpoint of another architecture (no tensor '" + name + "')");
    return it->second->value.cast<float>().eval();
  };
  for (const auto& n : names) {
    c.weights.push_back(get("model/" + n));
    c.adam_m.push_back(get("adam_m/" + n));
    c.adam_v.push_back(get("adam_v/" + n));
    if (has_best) c.best.push_back(get("best/" + n));
  }
  const std::size_t expected = names.size() * (has_best ? 4 : 3);
  if (file.tensors.size() != expected) throw FileError(path, "checkpoint of another architecture (extra tensors)");
  return c;
}

}  // namespace pm::recon::train
