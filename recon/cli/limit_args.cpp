#include "recon/cli/limit_args.h"

namespace pm::cli {

geo::NiftiReadOptions Limits::nifti() const {
  geo::NiftiReadOptions options;
  options.max_bytes = static_cast<std::uint64_t>(image_mb * (1 << 20));
  return options;
}

void limit_options(ArgParser& args, Limits& limits, std::initializer_list<LimitKind> kinds) {
  for (const LimitKind kind : kinds) switch (kind) {
      case LimitKind::image:
        args.option(limit_image_mb, 0, "MB", "largest image size a NIfTI header may declare, in MiB", &limits.image_mb,
                    Range::positive());
        break;
      case LimitKind::voxels:
        args.option(limit_voxels, 0, "N", "largest volume built (slice interpolation, rasterised grid), in voxels",
                    &limits.voxels, Range::positive());
        break;
      case LimitKind::elements:
        args.option(limit_elements, 0, "N", "largest tetrahedral mesh (estimated from volume / size^3) or remeshed surface",
                    &limits.elements, Range::positive());
        break;
    }
}

}  // namespace pm::cli
