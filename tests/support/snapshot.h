// What a folder holds, to assert that a failed run changed nothing on disk.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace pm::test {

// Every entry under `dir` (recursively, hidden ones included) by its path relative to `dir`:
// "dir/" entries map to 0, files to "<size>:<crc32>". An absent `dir` gives an empty map.
std::map<std::string, std::string> snapshot(const std::string& dir);

// The entries that differ between two snapshots, one per line ("+ added", "- removed",
// "~ changed"); empty when they are equal.
std::string snapshot_diff(const std::map<std::string, std::string>& before,
                          const std::map<std::string, std::string>& after);

}  // namespace pm::test
