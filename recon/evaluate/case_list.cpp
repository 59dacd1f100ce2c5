#include "recon/evaluate/case_list.h"

#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "common/json.h"

namespace pm::eval {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(trim(f));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

// A file stem without the NIfTI extensions ("P001_labels.nii.gz" -> "P001_labels").
std::string scan_stem(const std::string& path) {
  std::string name = fs::path(path).filename().string();
  for (const char* ext : {".nii.gz", ".nii", ".gz"})
    if (name.size() > std::strlen(ext) && name.compare(name.size() - std::strlen(ext), std::string::npos, ext) == 0) {
      name.resize(name.size() - std::strlen(ext));
      break;
    }
  return name;
}

void add_organ(Scan& scan, OrganCase organ, const std::string& where) {
  for (const OrganCase& o : scan.organs) {
    if (o.organ == organ.organ) throw InputError(where + ": organ '" + organ.organ + "' appears twice for " + scan.mask_path);
    if (o.label == organ.label)
      throw InputError(where + ": label " + std::to_string(organ.label) + " appears twice for " + scan.mask_path);
  }
  scan.organs.push_back(std::move(organ));
}

}  // namespace

int CaseList::organ_count() const {
  int n = 0;
  for (const Scan& s : scans) n += static_cast<int>(s.organs.size());
  return n;
}

CaseList cases_from_cohort(const std::string& dir, phantom::Split split) {
  const std::string manifest = (fs::path(dir) / "cohort.json").string();
  if (!fs::exists(manifest)) throw FileError(dir, "not a phantom cohort folder (no cohort.json)");
  const Json j = Json::read(manifest);
  CaseList list;
  list.source = dir;
  try {
    const Json& labels = j.at("labels");
    for (const Json& c : j.at("cases").elements()) {
      if (c.at("split").as_string() != phantom::split_name(split)) continue;
      Scan scan;
      scan.id = c.at("id").as_string();
      const Json& files = c.at("files");
      scan.mask_path = (fs::path(dir) / files.at("labels").as_string()).string();
      for (const auto& [organ, label] : labels.items())
        add_organ(scan, OrganCase{organ, static_cast<int>(label.as_int()), (fs::path(dir) / files.at(organ).as_string()).string()},
                  manifest);
      list.scans.push_back(std::move(scan));
    }
  } catch (const FileError&) {
    throw;
  } catch (const InputError& e) {
    throw FileError(manifest, std::string("not a cohort manifest: ") + e.what());
  }
  if (list.scans.empty())
    throw FileError(manifest, std::string("the cohort has no subject in its ") + phantom::split_name(split) + " split");
  return list;
}

CaseList cases_from_manifest(const std::string& csv_path) {
  const Bytes bytes = read_file(csv_path);
  const std::string text(bytes.begin(), bytes.end());
  const fs::path base = fs::path(csv_path).parent_path();
  CaseList list;
  list.source = csv_path;
  std::stringstream in(text);
  std::string line;
  int line_number = 0;
  bool header = false;
  std::set<std::string> ids;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string where = csv_path + ":" + std::to_string(line_number);
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t.find('"') != std::string::npos) throw InputError(where + ": quoted fields are not supported");
    const std::vector<std::string> f = split_fields(t);
    if (!header) {
      if (f.size() < 3 || f.size() > 4 || f[0] != "mask" || f[1] != "label" || f[2] != "organ" ||
          (f.size() == 4 && f[3] != "truth_surface"))
        throw InputError(where + ": expected the header mask,label,organ[,truth_surface]");
      header = true;
      continue;
    }
    if (f.size() < 3 || f.size() > 4) throw InputError(where + ": expected 3 or 4 fields, got " + std::to_string(f.size()));
    if (f[0].empty()) throw InputError(where + ": empty mask path");
    int label = 0;
    try {
      std::size_t used = 0;
      label = std::stoi(f[1], &used);
      if (used != f[1].size()) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw InputError(where + ": label '" + f[1] + "' is not an integer");
    }
    if (label < 1 || label > 32767) throw InputError(where + ": label " + f[1] + " is outside [1, 32767]");
    if (f[2].empty()) throw InputError(where + ": empty organ name");
    const std::string mask = (base / f[0]).string();
    const std::string truth = f.size() == 4 && !f[3].empty() ? (base / f[3]).string() : std::string();
    if (!fs::exists(mask)) throw FileError(mask, std::string("no such file (") + where + ")");
    if (!truth.empty() && !fs::exists(truth)) throw FileError(truth, std::string("no such file (") + where + ")");
    Scan* scan = nullptr;
    for (Scan& s : list.scans)
      if (s.mask_path == mask) scan = &s;
    if (!scan) {
      Scan s;
      s.mask_path = mask;
      s.id = scan_stem(mask);
      for (int k = 2; ids.count(s.id); ++k) s.id = scan_stem(mask) + "-" + std::to_string(k);
      ids.insert(s.id);
      list.scans.push_back(std::move(s));
      scan = &list.scans.back();
    }
    add_organ(*scan, OrganCase{f[2], label, truth}, where);
  }
  if (!header) throw InputError(csv_path + ": empty manifest (expected the header mask,label,organ[,truth_surface])");
  if (list.scans.empty()) throw InputError(csv_path + ": the manifest lists no organ");
  return list;
}

CaseList load_cases(const std::string& path) {
  if (fs::is_directory(path)) return cases_from_cohort(path);
  if (!fs::exists(path)) throw FileError(path, "no such file or folder");
  return cases_from_manifest(path);
}

}  // namespace pm::eval
