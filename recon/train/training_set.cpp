#include "recon/train/training_set.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "common/json.h"

namespace pm::recon::train {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split_row(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string field; std::getline(s, field, ',');) out.push_back(trim(field));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

Split parse_split(const std::string& s) {
  if (s == "train") return Split::train;
  if (s == "val") return Split::val;
  if (s == "test") return Split::test;
  throw InputError("split '" + s + "' is not train, val or test");
}

void add_organ(TrainingSet& set, const std::string& organ) {
  if (std::find(set.organs.begin(), set.organs.end(), organ) == set.organs.end()) set.organs.push_back(organ);
}

std::string joined(const fs::path& folder, const std::string& relative) {
  const fs::path p(relative);
  return (p.is_absolute() ? p : folder / p).lexically_normal().string();
}

}  // namespace

const char* split_name(Split split) {
  switch (split) {
    case Split::train: return "train";
    case Split::val: return "val";
    default: return "test";
  }
}

void check_organ_name(const std::string& name) {
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
  if (!ok) throw InputError("organ name '" + name + "' is not [a-z0-9_-]+");
  if (name == "unknown") throw InputError("'unknown' is reserved for the organ-agnostic slot");
}

std::vector<int> TrainingSet::indices(Split split) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < cases.size(); ++i)
    if (cases[i].split == split) out.push_back(static_cast<int>(i));
  return out;
}

bool TrainingSet::all_have_truth(Split split) const {
  for (const auto& c : cases)
    if (c.split == split && c.truth.empty()) return false;
  return true;
}

TrainingSet read_cohort(const std::string& dir) {
  const std::string manifest = (fs::path(dir) / "cohort.json").string();
  const Json j = Json::read(manifest);
  TrainingSet set;
  set.source = dir;
  try {
    std::vector<std::pair<std::string, int>> organs;
    for (const auto& [organ, label] : j.at("labels").items()) {
      const std::int64_t value = label.as_int();
      if (value < 1 || value > std::numeric_limits<int>::max())
        throw InputError("label " + std::to_string(value) + " of organ '" + organ + "' is not a positive 32-bit integer");
      check_organ_name(organ);
      organs.emplace_back(organ, static_cast<int>(value));
      add_organ(set, organ);
    }
    for (const Json& c : j.at("cases").elements()) {
      const std::string id = c.at("id").as_string();
      const Split split = parse_split(c.at("split").as_string());
      const Json& files = c.at("files");
      const std::string labels = joined(dir, files.at("labels").as_string());
      for (const auto& [organ, label] : organs) {
        TrainingCase t;
        t.id = id + "/" + organ;
        t.organ = organ;
        t.mask = labels;
        t.label = label;
        if (const Json* truth = files.find(organ)) t.truth = joined(dir, truth->as_string());
        t.split = split;
        set.cases.push_back(std::move(t));
      }
    }
  } catch (const FileError&) {
    throw;
  } catch (const InputError& e) {
    throw FileError(manifest, e.what());
  }
  for (const auto& c : set.cases) {
    if (!fs::exists(c.mask)) throw FileError(manifest, c.id + ": the label map " + c.mask + " does not exist");
    if (!c.truth.empty() && !fs::exists(c.truth))
      throw FileError(manifest, c.id + ": the true surface " + c.truth + " does not exist");
  }
  if (set.cases.empty()) throw FileError(manifest, "no cases");
  return set;
}

TrainingSet read_manifest(const std::string& csv) {
  const Bytes bytes = read_file(csv);
  const std::string text(bytes.begin(), bytes.end());
  const fs::path folder = fs::path(csv).parent_path();
  TrainingSet set;
  set.source = csv;
  std::stringstream s(text);
  std::vector<std::string> header;
  int column_mask = -1, column_label = -1, column_organ = -1, column_truth = -1, column_split = -1;
  int line_number = 0;
  for (std::string line; std::getline(s, line);) {
    ++line_number;
    if (trim(line).empty()) continue;
    const std::vector<std::string> fields = split_row(line);
    auto fail = [&](const std::string& what) -> void {
      throw FileError(csv, "line " + std::to_string(line_number) + ": " + what);
    };
    if (header.empty()) {
      header = fields;
      for (std::size_t k = 0; k < header.size(); ++k) {
        const std::string& h = header[k];
        int* column = h == "mask" ? &column_mask
                      : h == "label" ? &column_label
                      : h == "organ" ? &column_organ
                      : h == "truth_surface" ? &column_truth
                      : h == "split" ? &column_split
                                     : nullptr;
        if (!column) fail("unknown column '" + h + "' (expected mask,label,organ[,truth_surface][,split])");
        if (*column >= 0) fail("column '" + h + "' appears twice");
        *column = static_cast<int>(k);
      }
      if (column_mask < 0 || column_label < 0 || column_organ < 0)
        fail("the header must name the columns mask, label and organ");
      continue;
    }
    if (fields.size() != header.size())
      fail(std::to_string(fields.size()) + " fields, the header has " + std::to_string(header.size()));
    auto field = [&](int column) { return fields[static_cast<std::size_t>(column)]; };
    TrainingCase t;
    t.id = fs::path(csv).filename().string() + ":" + std::to_string(line_number);
    if (field(column_mask).empty()) fail("empty mask path");
    t.mask = joined(folder, field(column_mask));
    const std::string label = field(column_label);
    const auto [end, ec] = std::from_chars(label.data(), label.data() + label.size(), t.label);
    if (ec != std::errc() || end != label.data() + label.size() || t.label < 1)
      fail("label '" + label + "' is not a positive integer");
    t.organ = field(column_organ);
    std::transform(t.organ.begin(), t.organ.end(), t.organ.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    try {
      check_organ_name(t.organ);
      if (column_split >= 0) t.split = parse_split(field(column_split));
    } catch (const InputError& e) {
      fail(e.what());
    }
    if (column_truth >= 0 && !field(column_truth).empty()) t.truth = joined(folder, field(column_truth));
    if (!fs::exists(t.mask)) fail("the mask " + t.mask + " does not exist");
    if (!t.truth.empty() && !fs::exists(t.truth)) fail("the true surface " + t.truth + " does not exist");
    add_organ(set, t.organ);
    set.cases.push_back(std::move(t));
  }
  if (header.empty()) throw FileError(csv, "empty manifest (expected a header mask,label,organ[,truth_surface][,split])");
  if (set.cases.empty()) throw FileError(csv, "no cases after the header");
  return set;
}

TrainingSet read_training_set(const std::string& path) {
  if (fs::is_directory(path)) {
    if (!fs::exists(fs::path(path) / "cohort.json"))
      throw FileError(path, "a folder without cohort.json (expected `pelvimesh phantom` output or a manifest CSV)");
    return read_cohort(path);
  }
  return read_manifest(path);
}

}  // namespace pm::recon::train
