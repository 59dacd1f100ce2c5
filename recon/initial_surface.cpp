#include "recon/initial_surface.h"

#include <limits>

#include "common/error.h"
#include "geometry/distance_transform.h"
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

// Components and genus only: the self-intersection search is not needed on marching cubes output.
const geo::MeshCheckOptions topology_only{.find_self_intersections = false};

bool touches_border(const geo::Mask& m) {
  const geo::VoxelBox box = geo::bounding_box(m);
  for (int a = 0; a < 3; ++a)
    if (box.begin[a] == 0 || box.end[a] == m.dims[a]) return true;
  return false;
}

struct Kept {
  geo::Mask mask;
  int count = 0;  // components kept
};

// The largest component and every other one whose nearest voxel centre lies within `gap_mm` of a
// kept one (repeatedly, so a chain of pieces is kept): a thin part that thick slices cut off from
// the rest of the organ is still the organ. Farther components are dropped. gap_mm < 0: the
// largest alone.
Kept keep_near_components(const geo::Components& parts, double gap_mm) {
  Kept kept;
  kept.mask = geo::Mask(parts.labels.dims, parts.labels.voxel_to_world, 0);
  if (parts.count() == 0) return kept;
  int largest = 0;
  for (int c = 1; c < parts.count(); ++c)
    if (parts.sizes[static_cast<std::size_t>(c)] > parts.sizes[static_cast<std::size_t>(largest)]) largest = c;
  std::vector<char> taken(static_cast<std::size_t>(parts.count()), 0);
  auto take = [&](int c) {
    taken[static_cast<std::size_t>(c)] = 1;
    kept.count += 1;
    for (std::size_t v = 0; v < kept.mask.data.size(); ++v)
      if (parts.labels.data[v] == c + 1) kept.mask.data[v] = 1;
  };
  take(largest);
  for (bool grew = gap_mm >= 0.0; grew;) {
    grew = false;
    const geo::ScalarField distance = geo::distance_transform(kept.mask);
    std::vector<float> nearest(static_cast<std::size_t>(parts.count()), std::numeric_limits<float>::infinity());
    for (std::size_t v = 0; v < kept.mask.data.size(); ++v) {
      const int c = parts.labels.data[v] - 1;
      if (c >= 0 && !taken[static_cast<std::size_t>(c)])
        nearest[static_cast<std::size_t>(c)] = std::min(nearest[static_cast<std::size_t>(c)], distance.data[v]);
    }
    for (int c = 0; c < parts.count(); ++c)
      if (!taken[static_cast<std::size_t>(c)] && nearest[static_cast<std::size_t>(c)] <= gap_mm) {
        take(c);
        grew = true;
      }
  }
  return kept;
}

// An extracted surface and its genus (-1: not closed or not manifold), from one check_mesh.
struct Extracted {
  geo::Mesh mesh;
  int genus = -1;
};

// Marching cubes on the mask or on its slice interpolation; inner shells (a background pocket
// touching the outside only diagonally) are dropped, keeping the outer surface (the largest
// component).
Extracted extract(const geo::Mask& mask, const std::string& source, const InitialSurfaceOptions& options) {
  geo::Mesh mesh;
  if (options.method == SurfaceMethod::marching_cubes) {
    mesh = geo::marching_cubes(mask);
  } else {
    geo::SliceInterpolationOptions si;
    si.factor = options.interpolation_factor;
    si.max_voxels = options.max_voxels;
    try {
      mesh = geo::marching_cubes(geo::interpolate_slices(mask, si), 0.0f);
    } catch (const LimitError& e) {
      throw LimitError(source + ": " + e.what(), e.limit());
    }
  }
  geo::MeshReport report = geo::check_mesh(mesh, topology_only);
  if (report.components > 1) {
    mesh = geo::keep_largest_component(mesh).mesh;
    report = geo::check_mesh(mesh, topology_only);
  }
  return {std::move(mesh), report.genus};
}

}  // namespace

InitialSurface initial_surface(const geo::LabelMap& labels, const std::vector<int>& selected, const std::string& source,
                               const InitialSurfaceOptions& options) {
  if (selected.empty()) throw InputError(source + ": no label selected");
  for (int l : selected)
    if (l == 0) throw InputError(source + ": label 0 is the background, not an organ");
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
  const geo::Mask cropped = geo::crop_to_bounding_box(input, 5).mask;
  const geo::Components parts = geo::connected_components(cropped, geo::Connectivity::six);
  out.components = parts.count();
  if (out.components > 1 && options.strict)
    throw FileError(source, "the mask has " + std::to_string(out.components) +
                                " separate components (--strict refuses to drop any)");
  const double gap = options.bridge_gap_mm == 0.0 ? 1.5 * input.spacing().maxCoeff() : options.bridge_gap_mm;
  const Kept kept = keep_near_components(parts, gap);
  out.components_bridged = kept.count - 1;
  out.voxels_removed = geo::count_foreground(cropped) - geo::count_foreground(kept.mask);
  if (out.components_bridged > 0)
    out.warnings.push_back("kept " + std::to_string(out.components_bridged) + " part(s) within " +
                           std::to_string(gap).substr(0, 4) + " mm of the largest component (the organ is one piece; " +
                           "the fit bridges the gaps)");
  if (kept.count < out.components)
    out.warnings.push_back("dropped " + std::to_string(out.components - kept.count) + " of " +
                           std::to_string(out.components) + " components (" + std::to_string(out.voxels_removed) +
                           " voxels) farther from the organ");
  geo::FillResult filled = geo::fill_cavities(kept.mask, geo::Connectivity::six);
  out.cavities_filled = filled.report.num_cavities;
  out.voxels_filled = filled.report.voxels_filled;
  if (out.cavities_filled > 0)
    out.warnings.push_back("filled " + std::to_string(out.cavities_filled) + " enclosed cavit" +
                           (out.cavities_filled == 1 ? "y" : "ies") + " (" + std::to_string(out.voxels_filled) +
                           " voxels)");
  out.mask = std::move(filled.mask);
  if (out.touches_border) out.warnings.push_back("the organ touches the image border: its surface is closed there");

  Extracted surface = extract(out.mask, source, options);
  out.mesh = std::move(surface.mesh);
  int genus = surface.genus;
  if (genus > 0 && options.remove_handles) {
    // Handles come from thin bridges (removed by opening) or tunnels (filled by closing) in the
    // segmentation, often between thick slices. Try both with growing balls and keep the candidate
    // that reaches genus 0 while changing the fewest voxels. The cleaned mask itself stays the
    // reference for the native DSC, so the cost of the repair stays visible.
    const int found = genus;
    const std::int64_t base = geo::count_foreground(out.mask);
    struct Candidate {
      bool opening;
      geo::ClosingOptions element;
    };
    std::vector<Candidate> candidates;
    for (double r : {1.0, 1.5, 2.0})
      for (bool opening : {false, true}) candidates.push_back({opening, {.radius = r}});
    // In-plane balls (mm radius below the slice spacing) close tunnels within thick slices.
    for (double r : {2.0, 4.0, 6.0}) candidates.push_back({false, {.radius = r, .unit = geo::RadiusUnit::mm}});
    std::int64_t best_change = -1;
    for (const Candidate& c : candidates) {
      geo::Mask repaired = c.opening ? geo::open_mask(out.mask, c.element) : geo::close_mask(out.mask, c.element);
      // An opening that cuts the organ in more pieces would drop anatomy: not a repair.
      if (c.opening && geo::connected_components(repaired, geo::Connectivity::six).count() > kept.count) continue;
      const std::int64_t change = std::abs(geo::count_foreground(repaired) - base);
      if (genus == 0 && change >= best_change) continue;
      Extracted candidate = extract(repaired, source, options);
      const int g = candidate.genus;
      if (g >= 0 && (g < genus || (g == genus && change < best_change))) {
        out.mesh = std::move(candidate.mesh);
        genus = g;
        best_change = change;
        out.handle_repair = c.opening ? "opening" : "closing";
        out.handle_repair_radius = c.element.radius;
        out.handle_repair_unit = c.element.unit == geo::RadiusUnit::mm ? "mm" : "voxels";
        out.voxels_changed_by_repair = change;
      }
    }
    if (!out.handle_repair.empty())
      out.warnings.push_back("removed " + std::to_string(found - genus) + " handle(s) by " + out.handle_repair +
                             " the mask (ball radius " + std::to_string(out.handle_repair_radius).substr(0, 3) + " " +
                             out.handle_repair_unit + ", " + std::to_string(out.voxels_changed_by_repair) +
                             " voxels changed)");
  }
  if (genus > 0)
    out.warnings.push_back("the surface has genus " + std::to_string(genus) + " (a handle or tunnel through the mask)");
  return out;
}

}  // namespace pm::recon
