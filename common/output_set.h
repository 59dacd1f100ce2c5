// All the outputs of one run, committed together: a run that fails leaves the file system as it
// found it (no partial file, no half of the outputs, no folder it created).
//
//   OutputSet outputs(force ? Overwrite::allow : Overwrite::refuse, {mask_path});
//   outputs.directory(out_dir, "--out-dir");              // created now, removed again on failure
//   const std::string stl = out_dir + "/bladder.stl";
//   outputs.file(stl, "--out-dir", {".stl", ".obj"});      // checked now, before any work
//   outputs.file(json_path, "--json", {".json"});
//   ... the run's work: an exception from here on leaves nothing behind ...
//   outputs.write_with(stl, [&](const std::string& tmp) { geo::write_mesh(tmp, mesh); });
//   outputs.write(json_path, json.dump(2) + "\n");
//   outputs.commit();                                      // all renamed into place together
//
// Each declaration checks its output before the run does any work, and throws
//   UsageError  when the path is empty, its extension is not one of `extensions` (compared
//               case-insensitively with the end of the name, so ".nii.gz" works), or another
//               output or folder of the run has the same path;
//   FileError   when the path is one of the run's inputs (also when overwriting is allowed), is a
//               directory, exists while overwriting is refused, or its folder is missing or not
//               writable.
// Every output is first written to a hidden temporary in its target folder whose name ends with
// the target's name (writers that choose the format by the extension see the right one; errors
// that name the temporary are rethrown naming the target). commit() renames them into place in
// declaration order, never over a file that appeared meanwhile when overwriting is refused, then
// removes the discarded files. Without commit() (an exception, an early return) the destructor
// removes the temporaries and the folders the run created. If a rename inside commit() fails (the
// folder vanished), it throws FileError: the outputs renamed before it stay, the rest are removed.
// Declarations and commit() are not thread-safe; write() and write_with() of different outputs
// may run on several threads at once.
#pragma once

#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "common/file_io.h"

namespace pm {

class OutputSet {
public:
  // `inputs`: the run's input files, which no output may replace (more with input()).
  explicit OutputSet(Overwrite overwrite = Overwrite::refuse, std::vector<std::string> inputs = {});
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  void input(const std::string& path);

  // An output file; `what` names it in errors (the option, e.g. "--json").
  void file(const std::string& path, const std::string& what, std::initializer_list<std::string_view> extensions = {});
  // A folder outputs go into, created now (with its missing parents) when absent.
  void directory(const std::string& path, const std::string& what);
  // A file of an earlier run that this run makes stale: removed by commit() if it exists.
  void discard(const std::string& path, const std::string& what);

  // Writes a declared output to its temporary: the bytes, or whatever `writer` writes to the
  // path it is given. InternalError if `path` was not declared with file().
  void write(const std::string& path, const Bytes& data) const;
  void write(const std::string& path, const std::string& text) const;
  void write_with(const std::string& path, const std::function<void(const std::string& tmp)>& writer) const;

  // Renames every output into place; InternalError if a declared file was never written.
  void commit();

private:
  enum class Kind { file, directory, discard };
  struct Entry {
    std::string path, key, what, tmp;  // key: absolute normalised path, for comparisons
    Kind kind;
  };
  Entry& declare(const std::string& path, const std::string& what, Kind kind);
  const Entry& find_file(const std::string& path) const;
  void roll_back() noexcept;

  Overwrite overwrite_;
  std::vector<std::string> inputs_;
  std::vector<Entry> entries_;
  std::vector<std::string> created_dirs_;  // parents first
  bool committed_ = false;
};

}  // namespace pm
