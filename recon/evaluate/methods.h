// The reconstruction methods `pelvimesh evaluate` compares (the rows of the tables), what each
// needs, and how one organ is reconstructed by one of them.
//
//   mc          marching cubes of the cleaned mask (recon/initial_surface.h)
//   laplacian, taubin, hc   mc + that smoother, METHOD.md §6 settings (geo::smooth)
//   wsinc       mc + Taubin's windowed-sinc filter as 3D Slicer applies it (geo::smooth)
//   interp      shape-based slice interpolation of the mask, then marching cubes
//   cold        the cold-start fit (recon/fit.h defaults: 1000 iterations), with its curve
//   network     the trained model's prediction alone (no refinement)
//   hybrid      recon::reconstruct: the network's hot start refined for 100 iterations, the
//               organs of the scan together and kept apart (the paper's method and ours)
//   hot         the network's prediction refined by fit_template (hot_start_refinement) for as
//               many iterations as the cold fit, organ by organ: Fig. 6's hot curve
//   NAME        an ablation model's prediction alone (`--ablation NAME=MODEL`; Table 2, Fig. 5)
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "geometry/smoothing.h"
#include "recon/evaluate/case_list.h"
#include "recon/evaluate/measure.h"
#include "recon/evaluate/result.h"
#include "recon/fit.h"
#include "recon/hot_start.h"
#include "recon/initial_surface.h"
#include "recon/organ_input.h"

namespace pm::eval {

enum class MethodKind { marching_cubes, smoothed, slice_interpolation, cold_fit, network, hybrid, refined };

struct MethodSpec {
  std::string name;   // row name, --methods token, cache key part
  MethodKind kind = MethodKind::marching_cubes;
  geo::Smoother smoother = geo::Smoother::none;  // smoothed
  std::string model;  // network / hybrid / refined: "" the main model, else the ablation's name
  bool needs_model() const { return kind == MethodKind::network || kind == MethodKind::hybrid || kind == MethodKind::refined; }
  bool template_based() const { return kind == MethodKind::cold_fit || needs_model(); }
};

// Every method known, in table order: the classic ones, then `network`, `hybrid` and `hot` when
// there is a main model, then one row per ablation model name.
std::vector<MethodSpec> available_methods(bool main_model, const std::vector<std::string>& ablations);
// A comma-separated selection of available_methods by name (order kept as available_methods');
// "all" or empty: all of them. Throws UsageError naming an unknown or unavailable method.
std::vector<MethodSpec> select_methods(const std::string& list, bool main_model, const std::vector<std::string>& ablations);

// The trained models of a run, shared by all threads (predict_canonical is thread-safe; a mutex
// guards nothing else).
struct Models {
  std::unique_ptr<recon::TrainedModel> main;
  std::map<std::string, std::unique_ptr<recon::TrainedModel>> ablations;
  recon::TrainedModel& get(const std::string& name);  // "" the main model; InternalError if absent
  std::string checksum(const std::string& name) const;  // "" when absent
};

struct MethodOptions {
  recon::FitOptions fit;      // the cold fit; its iterations, target points and seed also the hot refinement's
  int hybrid_iterations = 100;  // refinement steps of `hybrid` (the paper's 100)
  int curve_every = 50;       // > 0: a curve point every k iterations (cold, hot)
  MeasureOptions measure;     // for the curve points
};

// What the methods of one organ share, computed on first use and kept (one organ at a time).
class OrganData {
public:
  OrganData(const geo::LabelMap& labels, int label, std::string source, const geo::Mesh* truth);
  const recon::InitialSurface& marching_cubes();
  const recon::InitialSurface& interpolated();
  const recon::OrganInput& network_input(const recon::TrainedModel& model);
  const Reference& reference();
  // Seconds spent making what `kind` (with `model`) uses, charged to every method that uses it.
  double setup_seconds(const MethodSpec& method, const Models& models) const;

private:
  const geo::LabelMap& labels_;
  int label_;
  std::string source_;
  const geo::Mesh* truth_;
  std::optional<recon::InitialSurface> mc_, interpolated_;
  std::map<std::string, recon::OrganInput> inputs_;  // by input-option key
  std::optional<Reference> reference_;
  double mc_seconds_ = 0, interpolated_seconds_ = 0;
  std::map<std::string, double> input_seconds_;
};

struct MethodRun {
  geo::Mesh mesh;                       // world mm
  std::optional<geo::MatX3d> ls_before;  // canonical positions before the deformation (LS)
  std::vector<CurvePoint> curve;
  double seconds = 0;                   // the method's own work, without setup_seconds
  int iterations = -1;                  // of the fit that made the surface; -1: none
};

// Throws what the steps throw (InputError for a mask it cannot reconstruct). Not for `hybrid`.
MethodRun run_method(const MethodSpec& method, OrganData& organ, const std::string& organ_name, Models& models,
                     const MethodOptions& options);

// The hybrid rows of one scan: recon::reconstruct over its organs together. An organ whose input
// cannot be made (organs[o].network_input throws) gets that error and is left out of the call;
// an error of the call itself is every remaining organ's. Each run's seconds: the organ's input,
// network, refinement and checks, plus its share of the contact checks.
struct HybridRuns {
  std::vector<std::optional<MethodRun>> runs;  // per organ
  std::vector<std::string> errors;             // per organ, "" when it ran
};
HybridRuns run_hybrid(const MethodSpec& method, const geo::LabelMap& labels, const std::vector<OrganCase>& organs,
                      std::vector<OrganData*> data, const std::string& source, Models& models, const MethodOptions& options);

}  // namespace pm::eval
