// Fuzz targets for what training reads besides masks and meshes: JSON (cohort.json, checkpoint
// metadata; common/json.h through nlohmann-json) and the training set (recon/train/
// training_set.h: a manifest CSV, or a cohort folder's cohort.json).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "common/json.h"
#include "recon/train/training_set.h"
#include "tests/fuzz/fuzz_target.h"

namespace {

namespace fs = std::filesystem;

// Writes in place (not write_file_atomic, whose temporary names are random: the code that makes
// them would make each run's coverage differ).
void write_plain(const fs::path& path, const pm::Bytes& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  pm::fuzz::require(static_cast<bool>(out), "the scratch file is written");
}

// The readers take paths: one scratch folder per process, removed at exit, holding the files the
// seeds name (only their existence is checked): labels.nii.gz and truth.stl, beside cases.csv
// and in cohort/. Its name has the same length in every process (the pid zero-padded), so the
// paths the readers build, and the code they run, do not depend on the pid: a seeded run of
// run_fuzzers.sh ci is the same on every machine.
std::string scratch_name() {
  std::string pid = std::to_string(::getpid());
  return "pelvimesh_fuzz_train_" + std::string(pid.size() < 10 ? 10 - pid.size() : 0, '0') + pid;
}

struct Scratch {
  fs::path dir = fs::temp_directory_path() / scratch_name();
  Scratch() {
    fs::create_directories(dir / "cohort");
    for (const fs::path& folder : {dir, dir / "cohort"})
      for (const char* name : {"labels.nii.gz", "truth.stl"}) write_plain(folder / name, {});
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const fs::path& scratch() {
  static const Scratch s;
  return s.dir;
}

void check_set(const pm::recon::train::TrainingSet& set) {
  for (const auto& c : set.cases) {
    pm::fuzz::require(c.label > 0, "a training case has a positive label");
    pm::fuzz::require(!c.organ.empty(), "a training case names its organ");
  }
}

}  // namespace

PELVIMESH_FUZZ_TARGET(json) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pm::Json j;
  try {
    j = pm::Json::parse(text, "fuzz");
  } catch (const pm::InputError&) {
    return false;
  }
  const std::string once = j.dump();
  pm::fuzz::require(pm::Json::parse(once, "fuzz-again").dump() == once, "a JSON value's text reads back to itself");
  pm::fuzz::require(pm::Json::parse(j.dump(2), "fuzz-again").dump() == once, "pretty-printed JSON reads back the same");
  return true;
}

PELVIMESH_FUZZ_TARGET(training_set) {
  // The bytes as a manifest CSV and as a cohort folder's cohort.json.
  const pm::Bytes bytes(data, data + size);
  bool accepted = false;
  const std::string csv = (scratch() / "cases.csv").string();
  write_plain(csv, bytes);
  try {
    check_set(pm::recon::train::read_manifest(csv));
    accepted = true;
  } catch (const pm::InputError&) {
  }
  const fs::path cohort = scratch() / "cohort";
  write_plain(cohort / "cohort.json", bytes);
  try {
    check_set(pm::recon::train::read_cohort(cohort.string()));
    accepted = true;
  } catch (const pm::InputError&) {
  }
  return accepted;
}
