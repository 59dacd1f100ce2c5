// The bounds on work a command accepts (common/limits.h), as options: --max-image-mb,
// --max-voxels, --max-elements. A LimitError names the option that raises it (run_guarded).
#pragma once

#include <initializer_list>

#include "common/limits.h"
#include "geometry/io/nifti.h"
#include "recon/cli/args.h"

namespace pm::cli {

enum class LimitKind { image, voxels, elements };

struct Limits {
  double image_mb = static_cast<double>(default_max_image_bytes >> 20);
  double voxels = default_max_voxels;
  double elements = default_max_elements;

  geo::NiftiReadOptions nifti() const;
};

// Registers the options of `kinds` on `args`, writing into `limits`.
void limit_options(ArgParser& args, Limits& limits, std::initializer_list<LimitKind> kinds);

}  // namespace pm::cli
