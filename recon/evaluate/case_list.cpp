#include "recon/evaluate/case_list.h"

#include <cstring>
#include <filesystem>
#include <set>

#include "common/error.h"

namespace pm::eval {

namespace fs = std::filesystem;
using recon::train::Split;

namespace {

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

}  // namespace

int CaseList::organ_count() const {
  int n = 0;
  for (const Scan& s : scans) n += static_cast<int>(s.organs.size());
  return n;
}

CaseList cases_from_training_set(const recon::train::TrainingSet& set, std::optional<Split> split, bool cohort) {
  if (cohort && !split) split = Split::test;
  CaseList list;
  list.source = set.source;
  std::set<std::string> ids;
  for (const recon::train::TrainingCase& c : set.cases) {
    if (split && c.split != *split) continue;
    Scan* scan = nullptr;
    for (Scan& s : list.scans)
      if (s.mask_path == c.mask) scan = &s;
    if (!scan) {
      Scan s;
      s.mask_path = c.mask;
      const std::string base = cohort ? c.id.substr(0, c.id.find('/')) : scan_stem(c.mask);
      s.id = base;
      for (int k = 2; ids.count(s.id); ++k) s.id = base + "-" + std::to_string(k);
      ids.insert(s.id);
      list.scans.push_back(std::move(s));
      scan = &list.scans.back();
    }
    for (const OrganCase& o : scan->organs) {
      const std::string where = set.source + ": " + c.id + ": ";
      if (o.organ == c.organ) throw InputError(where + "organ '" + c.organ + "' appears twice for " + c.mask);
      if (o.label == c.label) throw InputError(where + "label " + std::to_string(c.label) + " appears twice for " + c.mask);
    }
    scan->organs.push_back(OrganCase{c.organ, c.label, c.truth});
  }
  if (list.scans.empty())
    throw FileError(set.source, split ? std::string("no case in its ") + recon::train::split_name(*split) + " split" : "no case");
  return list;
}

CaseList load_cases(const std::string& path, std::optional<Split> split) {
  if (!fs::exists(path)) throw FileError(path, "no such file or folder");
  return cases_from_training_set(recon::train::read_training_set(path), split, fs::is_directory(path));
}

}  // namespace pm::eval
