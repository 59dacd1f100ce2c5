#include "recon/cli/file_kind.h"

#include <algorithm>
#include <cctype>

namespace pm::cli {

FileKind file_kind(const std::string& path) {
  std::string p = path;
  std::transform(p.begin(), p.end(), p.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  auto ends = [&](const char* suffix) {
    const std::string s(suffix);
    return p.size() >= s.size() && p.compare(p.size() - s.size(), s.size(), s) == 0;
  };
  if (ends(".nii") || ends(".nii.gz")) return FileKind::nifti;
  for (const char* ext : {".stl", ".obj", ".ply", ".off", ".vtk"})
    if (ends(ext)) return FileKind::mesh;
  return FileKind::unknown;
}

}  // namespace pm::cli
