#include "recon/initial_surface.h"

#include "common/error.h"
#include "geometry/labels.h"
#include "geometry/marching_cubes.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_repair.h"
#include "geometry/morphology.h"
#include "geometry/slice_interpolation.h"

namespace pm::recon {

namespace {

std::string label_list(const std::vector<int>& labels) {
  std::string s;
  for (std::size_t k = 0; k < labels.size(); ++k) s.append(k ? "," : "").append(std::to_string(labels[k]));
  return s;
}

bool touches_border(const geo::Mask& m) {
  const geo::VoxelBox box = geo::bounding_box(m);
  for (int a = 0; a < 3; ++a)
    if (box.begin[a] == 0 || box.end[a] == m.dims[a]) return true;
  return false;
}

}  // namespace

InitialSurface initial_surface(const geo::LabelMap& labels, const std::vector<int>& selected, const std::string& source,
                               const InitialSurfaceOptions& options) {
  if (selected.empty()) throw InputError(source + ": no label selected");
  geo::Mask mask = geo::extract_labels(labels, selected);
  if (geo::count_foreground(mask) == 0) {
    std::string present;
    for (const auto& s : geo::label_stats(labels)) present.append(present.empty() ? "" : ",").append(std::to_string(s.label));
    throw FileError(source, "label " + label_list(selected) + " is absent (labels present: " +
                                (present.empty() ? std::string("none") : present) + ")");
  }
  return initial_surface(mask, source, options);
}

InitialSurface initial_surface(const geo::Mask& input, const std::string& source, const InitialSurfaceOptions& options) {
  InitialSurface out;
  const std::int64_t voxels = geo::count_foreground(input);
  if (voxels == 0) throw FileError(source, "the mask is empty");
  if (voxels < options.min_voxels)
    throw FileError(source, "the organ has only " + std::to_string(voxels) + " voxel(s); at least " +
                                std::to_string(options.min_voxels) + " are needed");
  out.touches_border = touches_border(input);
  // Work on the organ's bounding box plus a margin for the surface and the interpolation; world
  // coordinates are unchanged.
  geo::KeepLargestResult largest =
      geo::keep_largest_component(geo::crop_to_bounding_box(input, 2).mask, geo::Connectivity::six);
  out.components = largest.report.num_components;
  out.voxels_removed = largest.report.voxels_removed;
  if (out.components > 1) {
    if (options.strict)
      throw FileError(source, "the mask has " + std::to_string(out.components) +
                                  " separate components (--strict refuses to drop any)");
    out.warnings.push_back("kept the largest of " + std::to_string(out.components) + " components (" +
                           std::to_string(out.voxels_removed) + " voxels dropped)");
  }
  geo::FillResult filled = geo::fill_cavities(largest.mask, geo::Connectivity::six);
  out.cavities_filled = filled.report.num_cavities;
  out.voxels_filled = filled.report.voxels_filled;
  if (out.cavities_filled > 0)
    out.warnings.push_back("filled " + std::to_string(out.cavities_filled) + " enclosed cavit" +
                           (out.cavities_filled == 1 ? "y" : "ies") + " (" + std::to_string(out.voxels_filled) +
                           " voxels)");
  out.mask = std::move(filled.mask);
  if (out.touches_border) out.warnings.push_back("the organ touches the image border: its surface is closed there");

  if (options.method == SurfaceMethod::marching_cubes) {
    out.mesh = geo::marching_cubes(out.mask);
  } else {
    geo::SliceInterpolationOptions si;
    si.factor = options.interpolation_factor;
    out.mesh = geo::marching_cubes(geo::interpolate_slices(out.mask, si), 0.0f);
  }
  // A diagonal-only background pocket can still give an inner shell: keep the outer surface.
  const int shells = geo::check_mesh(out.mesh).components;
  if (shells > 1) {
    out.mesh = geo::keep_largest_component(out.mesh).mesh;
    out.warnings.push_back("dropped " + std::to_string(shells - 1) + " inner surface shell(s)");
  }
  const geo::MeshReport report = geo::check_mesh(out.mesh);
  if (report.genus > 0)
    out.warnings.push_back("the surface has genus " + std::to_string(report.genus) +
                           " (a handle or tunnel through the mask)");
  return out;
}

}  // namespace pm::recon
