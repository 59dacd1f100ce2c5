// The work of `pelvimesh demo`: a patient's organs reconstructed by the hybrid method (the main
// job, recon::reconstruct with the trained model) beside the classic surfaces and the cold fit,
// each checked and compared with the mask it came from (recon::surface_facts), timed, and measured
// against the organ's true surface when one is known (a phantom's). The CLI parses, calls
// demo_patient and prints.
//
// Methods, in the order of the table:
//   marching_cubes         marching cubes of the cleaned mask (recon::initial_surface)
//   marching_cubes_taubin  the same, Taubin-smoothed (geo::Smoother::taubin, its defaults)
//   slice_interpolation    marching cubes of the shape-based interpolation between slices
//   fit                    the cold-start template fit (recon::fit_template, FitOptions) on the
//                          initial surface it defaults to (default_fit_target), as `pelvimesh fit`
//   hybrid                 the network's hot start refined (recon::reconstruct, all organs of the
//                          patient together, kept apart), as `pelvimesh reconstruct`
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
#include "recon/reconstruct.h"

namespace pm::recon {

enum class DemoMethod { marching_cubes, marching_cubes_taubin, slice_interpolation, fit, hybrid };
// The methods of one organ on its own (demo_organ), in the order of the table; the hybrid row
// (the patient's organs together) comes last in demo_patient.
inline constexpr std::array<DemoMethod, 4> kDemoMethods{DemoMethod::marching_cubes, DemoMethod::marching_cubes_taubin,
                                                       DemoMethod::slice_interpolation, DemoMethod::fit};
const char* demo_method_name(DemoMethod method);

struct DemoOptions {
  FitOptions fit;                 // the cold fit row
  ReconstructOptions hybrid;      // the hybrid row
  int distance_samples = 20000;   // area-uniform points per surface for the distance to the truth
  std::uint64_t distance_seed = 0;
};

struct DemoResult {
  DemoMethod method = DemoMethod::marching_cubes;
  geo::Mesh mesh;  // world mm
  SurfaceFacts facts;
  double seconds = 0;
  int iterations = 0;                             // of the template methods
  std::optional<geo::SurfaceDistances> to_truth;  // mm; when the true surface is known
  std::vector<std::string> warnings;              // of the initial surface (one line each)
};

// labels        the label map
// organ_labels  the labels merged into the organ
// source        the label map's file name, for error messages
// truth         the organ's true surface in world mm, or nullptr
std::vector<DemoResult> demo_organ(const geo::LabelMap& labels, const std::vector<int>& organ_labels,
                                   const std::string& source, const geo::Mesh* truth, const DemoOptions& options = {});

struct DemoOrgan {
  std::string name;
  int label = 0;
  std::vector<DemoResult> rows;  // kDemoMethods, then the hybrid
};

struct DemoPatient {
  Reconstruction hybrid;          // the main job's result (surfaces, contacts, times)
  std::vector<DemoOrgan> organs;  // in the order of `organs`
};

// organs  the organs to reconstruct (one label each)
// truths  one true surface per organ (world mm) or an empty vector (no truth known)
DemoPatient demo_patient(const geo::LabelMap& labels, const std::vector<OrganRequest>& organs, TrainedModel& model,
                         const std::vector<geo::Mesh>& truths, const std::string& source, const DemoOptions& options = {});

// The facts of one row (surface_facts' JSON plus method, seconds and the distances to the truth).
Json to_json(const DemoResult& result);

}  // namespace pm::recon
