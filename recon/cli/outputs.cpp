#include "recon/cli/outputs.h"

#include <unistd.h>

#include <filesystem>

#include "common/error.h"
#include "common/file_io.h"

namespace pm::cli {

namespace fs = std::filesystem;

void check_output(const std::string& output, const std::vector<std::string>& inputs, bool force) {
  std::error_code ec;
  if (output.empty()) throw InputError("empty output path");
  if (fs::is_directory(output, ec)) throw FileError(output, "is a directory, expected an output file");
  if (!fs::exists(output, ec)) return;
  for (const auto& in : inputs)
    if (fs::exists(in, ec) && fs::equivalent(in, output, ec))
      throw FileError(output, "is also an input of this command (refusing to overwrite it)");
  if (!force) throw FileError(output, "already exists (use --force to replace it)");
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw FileError(dir, "exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) throw FileError(dir, "cannot create directory: " + ec.message());
}

void write_json(const std::string& path, const Json& json) { write_file_atomic(path, json.dump(2) + "\n"); }

void mesh_output(OutputSet& outputs, const std::string& path, const std::string& what) {
  outputs.file(path, what, {".stl", ".obj", ".ply", ".off", ".vtk"});
}

void nifti_output(OutputSet& outputs, const std::string& path, const std::string& what) {
  if (!path.empty()) outputs.file(path, what, {".nii", ".nii.gz"});
}

void tet_output(OutputSet& outputs, const std::string& path, const std::string& what) {
  if (!path.empty()) outputs.file(path, what, {".msh", ".vtk", ".inp"});
}

void json_output(OutputSet& outputs, const std::string& path, const std::string& what) {
  if (!path.empty()) outputs.file(path, what, {".json"});
}

void csv_output(OutputSet& outputs, const std::string& path, const std::string& what) {
  if (!path.empty()) outputs.file(path, what, {".csv"});
}

void write_mesh(const OutputSet& outputs, const std::string& path, const geo::Mesh& mesh,
                const geo::MeshWriteOptions& options) {
  outputs.write_with(path, [&](const std::string& tmp) { geo::write_mesh(tmp, mesh, options); });
}

void write_json(const OutputSet& outputs, const std::string& path, const Json& json) {
  if (!path.empty()) outputs.write(path, json.dump(2) + "\n");
}

bool stderr_is_terminal() { return ::isatty(2) == 1; }

}  // namespace pm::cli
