// Bounds on the work and memory one call accepts, so that no input (a hostile header, absurd
// voxel sizes, a tiny element size) makes a run take minutes or gigabytes before it fails.
//
// Each bound is checked before the work starts, from what the input implies, and exceeding it
// throws LimitError (common/error.h): one line naming the input, the amount and the limit, with
// the limit's name in LimitError::limit(). The functions that check one take it in their options
// struct (defaults below); the CLI raises it with the option of that name (--max-image-mb,
// --max-voxels, --max-elements).
//
//   max_image_bytes  the size a NIfTI header declares (vox_offset + voxels x bytes per voxel):
//                    1 GiB, e.g. 1024^3 uint8 voxels or a 512 x 512 x 1024 int32 CT label map.
//   max_voxels       voxels of a volume a run builds beyond its inputs: the field of the slice
//                    interpolation, the grid of a rasterised label map. 2 x 10^7: the organs of
//                    the real CT and MRI masks interpolate to 0.8-3.7 x 10^6, a sagittal MRI grid
//                    holds ~5 x 10^6; at 6 x 10^7 the interpolation took 94 s and 1.5 GB (a CT
//                    reference grid for rasterize, 512 x 512 x 300, needs the limit raised).
//   max_elements     tetrahedra estimated from volume / size^3 before Gmsh, and triangles of a
//                    remeshed surface estimated from area / length^2: 10^7.
//
// Not raised by an option: coordinates in mm lie within +-max_coordinate_mm (1 km), for the
// surfaces a command reads (geo::check_coordinates_mm) and for the corners of a label map's grid
// (the NIfTI reader). Beyond, it is not an organ in mm, work sized by it would not end, and the
// 32-bit floats of STL and of NIfTI's sform keep less than 0.06 mm of it.
#pragma once

#include <cstdint>
#include <string>

namespace pm {

inline constexpr std::uint64_t default_max_image_bytes = std::uint64_t{1} << 30;
inline constexpr double default_max_voxels = 2e7;
inline constexpr double default_max_elements = 1e7;
inline constexpr double max_coordinate_mm = 1e6;

// The names LimitError::limit() reports.
inline constexpr const char* limit_image_mb = "max-image-mb";
inline constexpr const char* limit_voxels = "max-voxels";
inline constexpr const char* limit_elements = "max-elements";

// Throws LimitError("<what> <amount> <unit><detail>, above the limit of <limit> <unit>", name)
// when amount > limit or amount is not finite; `what` names the input and the quantity, e.g.
// "mask.nii.gz: the slice interpolation would build". Returns amount otherwise.
double check_limit(double amount, double limit, const std::string& name, const std::string& what,
                   const std::string& unit, const std::string& detail = "");

}  // namespace pm
