#include "recon/evaluate/cache.h"

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/file_io.h"

namespace pm::eval {

namespace fs = std::filesystem;

namespace {

std::string sanitise(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-') ? c : '_';
  return out.empty() ? "_" : out;
}

}  // namespace

const std::string& code_fingerprint() {
  static const std::string fingerprint = [] {
    Hash64 h;
    std::ifstream exe("/proc/self/exe", std::ios::binary);
    if (exe) {
      std::vector<char> buffer(1 << 20);
      while (exe.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || exe.gcount() > 0) {
        h.add_raw(buffer.data(), static_cast<std::size_t>(exe.gcount()));
        if (exe.eof()) break;
      }
      return "exe-" + h.hex();
    }
    h.add(__DATE__ " " __TIME__);
    return "build-" + h.hex();
  }();
  return fingerprint;
}

std::string file_fingerprint(const std::string& path) {
  if (path.empty()) return "";
  const Bytes bytes = read_file(path);
  Hash64 h;
  h.add_bytes(bytes);
  return h.hex();
}

ResultCache::ResultCache(std::string dir) : dir_(std::move(dir)) {}

std::string ResultCache::path(const OrganResult& row, const std::string& key) const {
  std::string name = "p";  // (built by appends: g++ 12 warns falsely on "p" + std::string&&)
  name += std::to_string(row.placement);
  for (const std::string& part : {sanitise(row.organ), sanitise(row.method), key}) {
    name += '_';
    name += part;
  }
  name += ".txt";
  return (fs::path(dir_) / sanitise(row.scan) / name).string();
}

std::optional<OrganResult> ResultCache::load(const OrganResult& row, const std::string& key) const {
  if (!enabled()) return std::nullopt;
  const std::string p = path(row, key);
  if (!fs::exists(p)) return std::nullopt;
  try {
    const Bytes bytes = read_file(p);
    OrganResult r = parse_result(std::string(bytes.begin(), bytes.end()), p);
    if (r.scan != row.scan || r.placement != row.placement || r.organ != row.organ || r.method != row.method)
      return std::nullopt;
    return r;
  } catch (const InputError&) {
    return std::nullopt;  // damaged: recompute (and overwrite)
  }
}

void ResultCache::store(const OrganResult& row, const std::string& key) const {
  if (!enabled()) return;
  const std::string p = path(row, key);
  fs::create_directories(fs::path(p).parent_path());
  write_file_atomic(p, serialize(row));
}

}  // namespace pm::eval
