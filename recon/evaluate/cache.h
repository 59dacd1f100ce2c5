// The resumable per-row cache of `pelvimesh evaluate`: one small text file per (scan, placement,
// organ, method) under DIR/cache/, named by a key that hashes everything the row depends on —
// the program's own bytes (any code change), the input files' bytes, the label, the method and
// its model's checksum, and every option that changes the row. A rerun reuses a file only when
// its key matches, so a changed option or binary recomputes instead of reusing a stale result.
// Files are written atomically (a killed run leaves no half file); a damaged file is recomputed.
#pragma once

#include <optional>
#include <string>

#include "common/hash.h"
#include "recon/evaluate/result.h"

namespace pm::eval {

// Hash64 of the running executable (/proc/self/exe), computed once per process; on a system
// without it, of the version string and build date (a weaker key, said so in docs/evaluation.md).
const std::string& code_fingerprint();

// Hash64 of a file's bytes ("" for an empty path). Throws FileError when it cannot be read.
std::string file_fingerprint(const std::string& path);

class ResultCache {
public:
  explicit ResultCache(std::string dir);  // "" disables the cache
  bool enabled() const { return !dir_.empty(); }
  // DIR/<scan>/p<placement>_<organ>_<method>_<key>.txt (names sanitised to [A-Za-z0-9._-]).
  std::string path(const OrganResult& row, const std::string& key) const;
  // The stored row, or nothing when absent, damaged or for another row.
  std::optional<OrganResult> load(const OrganResult& row, const std::string& key) const;
  void store(const OrganResult& row, const std::string& key) const;

private:
  std::string dir_;
};

}  // namespace pm::eval
