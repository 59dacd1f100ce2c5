// Outputs of a subcommand: every one is declared in a pm::OutputSet (common/output_set.h) before
// any work, with the format its extension must name, and all are committed together at the end,
// so a run that fails leaves nothing behind and an existing file is replaced only with --force.
//
//   OutputSet outputs(overwrite_if(force), inputs);
//   mesh_output(outputs, output, "-o");
//   json_output(outputs, json_path, "--json");        // no-op for an empty path (option not given)
//   ... work ...
//   write_mesh(outputs, output, mesh);
//   write_json(outputs, json_path, j);                // no-op for an empty path
//   outputs.commit();
#pragma once

#include <string>
#include <vector>

#include "common/json.h"
#include "common/output_set.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh.h"

namespace pm::cli {

inline Overwrite overwrite_if(bool force) { return force ? Overwrite::allow : Overwrite::refuse; }

// Declarations; each is a no-op for an empty path, except mesh_output (an output is required).
void mesh_output(OutputSet& outputs, const std::string& path, const std::string& what);   // .stl .obj .ply .off .vtk
void nifti_output(OutputSet& outputs, const std::string& path, const std::string& what);  // .nii .nii.gz
void tet_output(OutputSet& outputs, const std::string& path, const std::string& what);    // .msh .vtk .inp
void json_output(OutputSet& outputs, const std::string& path, const std::string& what);   // .json
void csv_output(OutputSet& outputs, const std::string& path, const std::string& what);    // .csv

// Writes to a declared output's temporary; the JSON pretty-printed and newline-terminated.
void write_mesh(const OutputSet& outputs, const std::string& path, const geo::Mesh& mesh,
                const geo::MeshWriteOptions& options = {});
void write_json(const OutputSet& outputs, const std::string& path, const Json& json);  // no-op for ""

// Throws InputError naming `output` if it is one of `inputs` (same file), is a directory, or
// exists while `force` is false. (Prefer declaring it in an OutputSet.)
void check_output(const std::string& output, const std::vector<std::string>& inputs, bool force);

// Creates `dir` if needed; throws InputError if it exists as a file or cannot be created.
// (Prefer OutputSet::directory, which removes it again when the run fails.)
void ensure_directory(const std::string& dir);

// Writes a JSON summary (pretty-printed, newline-terminated) atomically.
void write_json(const std::string& path, const Json& json);

// True when stderr is a terminal (progress lines are shown only then).
bool stderr_is_terminal();

}  // namespace pm::cli
