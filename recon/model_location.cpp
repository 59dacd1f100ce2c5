#include "recon/model_location.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "common/error.h"

#ifndef PELVIMESH_INSTALL_MODEL_DIR
#define PELVIMESH_INSTALL_MODEL_DIR ""
#endif
#ifndef PELVIMESH_SOURCE_MODEL_DIR
#define PELVIMESH_SOURCE_MODEL_DIR ""
#endif

namespace pm::recon {

namespace fs = std::filesystem;

namespace {

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

}  // namespace

std::vector<std::string> default_model_locations() {
  std::vector<std::string> out;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path().parent_path() / "share/pelvimesh/models" / default_model_name).lexically_normal().string());
  for (const char* dir : {PELVIMESH_INSTALL_MODEL_DIR, PELVIMESH_SOURCE_MODEL_DIR})
    if (*dir) {
      const std::string p = (fs::path(dir) / default_model_name).lexically_normal().string();
      bool seen = false;
      for (const auto& q : out) seen = seen || q == p;
      if (!seen) out.push_back(p);
    }
  return out;
}

std::string find_model(const std::string& explicit_path) {
  if (!explicit_path.empty()) {
    if (!is_file(explicit_path)) throw FileError(explicit_path, "no such model file (--model)");
    return explicit_path;
  }
  if (const char* env = std::getenv("PELVIMESH_MODEL"); env && *env) {
    if (!is_file(env)) throw FileError(env, "no such model file (PELVIMESH_MODEL)");
    return env;
  }
  std::string looked;
  for (const auto& p : default_model_locations()) {
    if (is_file(p)) return p;
    looked += (looked.empty() ? "" : ", ") + p;
  }
  throw FileError(default_model_name, "no model found: give --model FILE or set PELVIMESH_MODEL (looked in " +
                                          (looked.empty() ? std::string("no default location") : looked) + ")");
}

}  // namespace pm::recon
