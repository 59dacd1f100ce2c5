// Which kind of file a path names, by its extension (case-insensitive).
#pragma once

#include <string>

namespace pm::cli {

enum class FileKind { nifti, mesh, unknown };

FileKind file_kind(const std::string& path);

}  // namespace pm::cli
