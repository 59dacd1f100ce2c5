// The work of `pelvimesh demo` on one organ: its surface by each method of the comparison, each
// checked and compared with the mask it came from (recon::surface_facts), timed, and measured
// against the organ's true surface when one is known (a phantom's). The CLI parses, calls this
// per organ and prints; the reconstruction row is the one place that names the reconstruction.
//
// Methods, in the order of the table:
//   marching_cubes         marching cubes of the cleaned mask (recon::initial_surface)
//   marching_cubes_taubin  the same, Taubin-smoothed (geo::Smoother::taubin, its defaults)
//   slice_interpolation    marching cubes of the shape-based interpolation between slices
//   fit                    the cold-start template fit (recon::fit_template, FitOptions) on the
//                          initial surface it defaults to (default_fit_target), as `pelvimesh fit`
// seconds: from the label map to the surface (the initial surface included: each is extracted
// once and its time counted in every row built on it), not the checks.
// Throws InputError (naming `source`) when the organ's labels are absent or too small.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/json.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "geometry/metrics.h"
#include "recon/fit.h"
#include "recon/organ_summary.h"

namespace pm::recon {

enum class DemoMethod { marching_cubes, marching_cubes_taubin, slice_interpolation, fit };
inline constexpr std::array<DemoMethod, 4> kDemoMethods{DemoMethod::marching_cubes, DemoMethod::marching_cubes_taubin,
                                                       DemoMethod::slice_interpolation, DemoMethod::fit};
const char* demo_method_name(DemoMethod method);

struct DemoOptions {
  FitOptions fit;                 // the reconstruction row
  int distance_samples = 20000;   // area-uniform points per surface for the distance to the truth
  std::uint64_t distance_seed = 0;
};

struct DemoResult {
  DemoMethod method = DemoMethod::marching_cubes;
  geo::Mesh mesh;  // world mm
  SurfaceFacts facts;
  double seconds = 0;
  std::optional<geo::SurfaceDistances> to_truth;  // mm; when the true surface is known
  std::vector<std::string> warnings;              // of the initial surface (one line each)
};

// labels        the label map
// organ_labels  the labels merged into the organ
// source        the label map's file name, for error messages
// truth         the organ's true surface in world mm, or nullptr
std::vector<DemoResult> demo_organ(const geo::LabelMap& labels, const std::vector<int>& organ_labels,
                                   const std::string& source, const geo::Mesh* truth, const DemoOptions& options = {});

// The facts of one row (surface_facts' JSON plus method, seconds and the distances to the truth).
Json to_json(const DemoResult& result);

}  // namespace pm::recon
