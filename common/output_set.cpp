#include "common/output_set.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "common/error.h"

namespace pm {

namespace fs = std::filesystem;

namespace {

// Absolute, normalised, symlinks of the existing part resolved, no trailing separator.
std::string path_key(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::absolute(path, ec);
  if (ec) p = fs::path(path);
  fs::path canonical = fs::weakly_canonical(p, ec);
  p = ec ? p.lexically_normal() : canonical;
  std::string s = p.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

bool ends_with_ci(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) !=
        std::tolower(static_cast<unsigned char>(suffix[i])))
      return false;
  return true;
}

std::string extension_list(std::initializer_list<std::string_view> extensions) {
  std::string out;
  std::size_t k = 0;
  for (auto e : extensions) {
    if (k > 0) out += k + 1 == extensions.size() ? " or " : ", ";
    out.append(e);
    ++k;
  }
  return out;
}

// A hidden name in the target's folder, unique to this process and call, ending with the
// target's name (shortened to its last 96 characters so the result stays within NAME_MAX).
std::string temporary_for(const std::string& key) {
  static std::atomic<unsigned> counter{0};
  static const unsigned salt = std::random_device{}();
  const fs::path target(key);
  std::string name = target.filename().string();
  if (name.size() > 96) name = name.substr(name.size() - 96);
  const std::string tmp = ".pelvimesh-" + std::to_string(::getpid()) + "-" + std::to_string(salt % 100000) + "-" +
                          std::to_string(counter++) + "-" + name;
  return (target.parent_path() / tmp).string();
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  if (from.empty()) return text;
  for (std::size_t pos = 0; (pos = text.find(from, pos)) != std::string::npos; pos += to.size())
    text.replace(pos, from.size(), to);
  return text;
}

bool same_existing_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

// Renames without replacing an existing target (renameat2 RENAME_NOREPLACE; where the file
// system lacks it, a check then a rename).
int rename_no_replace(const std::string& from, const std::string& to) {
#ifdef RENAME_NOREPLACE
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return 0;
  if (errno != EINVAL && errno != ENOSYS) return errno;
#endif
  std::error_code ec;
  if (fs::exists(fs::symlink_status(to, ec))) return EEXIST;
  return std::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
}

}  // namespace

OutputSet::OutputSet(Overwrite overwrite, std::vector<std::string> inputs)
    : overwrite_(overwrite), inputs_(std::move(inputs)) {}

OutputSet::~OutputSet() {
  if (!committed_) roll_back();
}

void OutputSet::input(const std::string& path) { inputs_.push_back(path); }

OutputSet::Entry& OutputSet::declare(const std::string& path, const std::string& what, Kind kind) {
  PELVIMESH_ASSERT(!committed_);
  if (path.empty()) throw UsageError(what + ": empty path");
  const std::string key = path_key(path);
  for (const auto& e : entries_) {
    if (e.key != key) continue;
    const std::string other = e.what == what ? "given twice" : "also the output of " + e.what;
    throw UsageError(what + ": " + path + " is " + other);
  }
  for (const auto& in : inputs_)
    if (path_key(in) == key || same_existing_file(in, path))
      throw FileError(path, "is also an input of this run (refusing to overwrite it)");
  entries_.push_back({path, key, what, "", kind});
  return entries_.back();
}

void OutputSet::file(const std::string& path, const std::string& what,
                     std::initializer_list<std::string_view> extensions) {
  if (extensions.size() > 0 &&
      std::none_of(extensions.begin(), extensions.end(), [&](std::string_view e) { return ends_with_ci(path, e); }))
    throw UsageError(what + ": " + path + ": expected a " + extension_list(extensions) + " file");
  Entry& e = declare(path, what, Kind::file);
  try {
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw FileError(path, "is a directory, expected an output file");
    if (overwrite_ == Overwrite::refuse && fs::exists(fs::symlink_status(path, ec)))
      throw FileError(path, "already exists (use --force to replace it)");
    const fs::path folder = fs::path(e.key).parent_path();
    if (!fs::is_directory(folder, ec)) throw FileError(path, "folder " + folder.string() + " does not exist");
    if (::access(folder.c_str(), W_OK | X_OK) != 0)
      throw FileError(path, "folder " + folder.string() + " is not writable");
  } catch (...) {
    entries_.pop_back();
    throw;
  }
  e.tmp = temporary_for(e.key);
}

void OutputSet::directory(const std::string& path, const std::string& what) {
  if (!path.empty())
    for (const auto& e : entries_)
      if (e.kind == Kind::directory && e.key == path_key(path)) return;  // declared already
  Entry& e = declare(path, what, Kind::directory);
  try {
    std::error_code ec;
    if (fs::exists(path, ec) && !fs::is_directory(path, ec)) throw FileError(path, "exists and is not a directory");
    std::vector<fs::path> missing;  // deepest first
    for (fs::path p(e.key); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      if (!fs::create_directory(*it, ec) || ec)
        throw FileError(path, "cannot create folder " + it->string() + ": " + (ec ? ec.message() : "failed"));
      created_dirs_.push_back(it->string());
    }
    if (::access(e.key.c_str(), W_OK | X_OK) != 0) throw FileError(path, "folder is not writable");
  } catch (...) {
    entries_.pop_back();
    throw;
  }
}

void OutputSet::discard(const std::string& path, const std::string& what) {
  declare(path, what, Kind::discard);
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    entries_.pop_back();
    throw FileError(path, "is a directory, expected a file");
  }
  if (overwrite_ == Overwrite::refuse && fs::exists(fs::symlink_status(path, ec))) {
    entries_.pop_back();
    throw FileError(path, "already exists (use --force to replace it)");
  }
}

const OutputSet::Entry& OutputSet::find_file(const std::string& path) const {
  for (const auto& e : entries_)
    if (e.kind == Kind::file && e.path == path) return e;
  throw InternalError("OutputSet: " + path + " was not declared as an output file");
}

void OutputSet::write(const std::string& path, const Bytes& data) const {
  write_with(path, [&](const std::string& tmp) { write_file_atomic(tmp, data); });
}

void OutputSet::write(const std::string& path, const std::string& text) const {
  write_with(path, [&](const std::string& tmp) { write_file_atomic(tmp, text); });
}

void OutputSet::write_with(const std::string& path, const std::function<void(const std::string&)>& writer) const {
  const Entry& e = find_file(path);
  PELVIMESH_ASSERT(!committed_);
  // Errors name the target, not the temporary.
  try {
    writer(e.tmp);
  } catch (const FileError& err) {
    throw FileError(err.file() == e.tmp ? e.path : replace_all(err.file(), e.tmp, e.path),
                    replace_all(err.problem(), e.tmp, e.path));
  } catch (const UsageError& err) {
    throw UsageError(replace_all(err.what(), e.tmp, e.path));
  } catch (const InputError& err) {
    throw InputError(replace_all(err.what(), e.tmp, e.path));
  }
}

void OutputSet::commit() {
  PELVIMESH_ASSERT(!committed_);
  std::error_code ec;
  for (const auto& e : entries_)
    if (e.kind == Kind::file && !fs::is_regular_file(e.tmp, ec)) {
      roll_back();
      throw InternalError("OutputSet: " + e.path + " was declared but never written");
    }
  for (auto& e : entries_) {
    if (e.kind != Kind::file) continue;
    const int err = overwrite_ == Overwrite::refuse ? rename_no_replace(e.tmp, e.key)
                                                    : (std::rename(e.tmp.c_str(), e.key.c_str()) == 0 ? 0 : errno);
    if (err != 0) {
      roll_back();
      throw FileError(e.path, err == EEXIST ? "appeared while the run was writing it (not replaced; use --force)"
                                            : std::string("cannot move the output into place: ") + std::strerror(err));
    }
    e.tmp.clear();
  }
  for (const auto& e : entries_)
    if (e.kind == Kind::discard) fs::remove(e.path, ec);
  committed_ = true;
}

void OutputSet::roll_back() noexcept {
  std::error_code ec;
  for (const auto& e : entries_)
    if (e.kind == Kind::file && !e.tmp.empty()) fs::remove(e.tmp, ec);
  // Only the folders this run created, deepest first, and only while empty.
  for (auto it = created_dirs_.rbegin(); it != created_dirs_.rend(); ++it) fs::remove(*it, ec);
  created_dirs_.clear();
}

}  // namespace pm
