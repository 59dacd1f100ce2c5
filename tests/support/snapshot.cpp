#include "tests/support/snapshot.h"

#include <filesystem>

#include "common/file_io.h"

namespace pm::test {

namespace fs = std::filesystem;

std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const std::string rel = fs::relative(it->path(), dir).string();
    if (it->is_directory()) {
      out.emplace(rel + '/', std::string(1, '0'));
    } else {
      const Bytes data = read_file(it->path().string());
      out[rel] = std::to_string(data.size()) + ":" + std::to_string(crc32(data.data(), data.size()));
    }
  }
  return out;
}

std::string snapshot_diff(const std::map<std::string, std::string>& before,
                          const std::map<std::string, std::string>& after) {
  std::string diff;
  for (const auto& [name, sum] : after) {
    const auto it = before.find(name);
    if (it == before.end()) diff += "+ " + name + "\n";
    else if (it->second != sum) diff += "~ " + name + "\n";
  }
  for (const auto& [name, sum] : before)
    if (!after.count(name)) diff += "- " + name + "\n";
  return diff;
}

}  // namespace pm::test
