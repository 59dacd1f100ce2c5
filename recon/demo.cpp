#include "recon/demo.h"

#include <chrono>
#include <tuple>

#include "common/error.h"
#include "common/parallel.h"

#include "geometry/smoothing.h"
#include "recon/initial_surface.h"

namespace pm::recon {

const char* demo_method_name(DemoMethod method) {
  switch (method) {
    case DemoMethod::marching_cubes: return "marching_cubes";
    case DemoMethod::marching_cubes_taubin: return "marching_cubes_taubin";
    case DemoMethod::slice_interpolation: return "slice_interpolation";
    case DemoMethod::fit: return "fit";
    case DemoMethod::hybrid: return "hybrid";
  }
  return "?";
}

namespace {

SurfaceMethod initial_method(DemoMethod method) {
  switch (method) {
    case DemoMethod::marching_cubes:
    case DemoMethod::marching_cubes_taubin: return SurfaceMethod::marching_cubes;
    case DemoMethod::slice_interpolation: return SurfaceMethod::slice_interpolation;
    case DemoMethod::fit:
    case DemoMethod::hybrid: return default_fit_target;
  }
  return SurfaceMethod::marching_cubes;
}

// The surface of a per-organ method and its iterations (the hybrid row is made by demo_patient).
std::pair<geo::Mesh, int> surface_of(DemoMethod method, const InitialSurface& initial, const DemoOptions& options) {
  switch (method) {
    case DemoMethod::marching_cubes:
    case DemoMethod::slice_interpolation: return {initial.mesh, 0};
    case DemoMethod::marching_cubes_taubin: return {geo::smooth(initial.mesh, geo::Smoother::taubin), 0};
    case DemoMethod::fit: {
      const FitResult fit = fit_template(initial.mesh, options.fit, &initial.mask);
      return {fit.mesh, fit.iterations_run};
    }
    case DemoMethod::hybrid: break;
  }
  throw InternalError("demo: the hybrid row is made for the whole patient");
}

// Facts and distances of one row.
void measure(DemoResult& r, const geo::Mask& mask, const geo::Mesh* truth, const DemoOptions& options) {
  r.facts = surface_facts(r.mesh, mask);
  if (truth) {
    Rng rng(options.distance_seed);
    r.to_truth = geo::surface_distances(r.mesh, *truth, options.distance_samples, rng);
  }
}

}  // namespace

std::vector<DemoResult> demo_organ(const geo::LabelMap& labels, const std::vector<int>& organ_labels,
                                   const std::string& source, const geo::Mesh* truth, const DemoOptions& options) {
  using Clock = std::chrono::steady_clock;
  // Each initial surface is extracted once; its time counts in every row built on it.
  struct Initial {
    SurfaceMethod method;
    InitialSurface surface;
    double seconds;
  };
  std::vector<Initial> initials;
  initials.reserve(kDemoMethods.size());  // references into it stay valid
  auto initial_for = [&](SurfaceMethod method) -> const Initial& {
    for (const auto& i : initials)
      if (i.method == method) return i;
    const auto t0 = Clock::now();
    InitialSurfaceOptions surface_options;
    surface_options.method = method;
    InitialSurface surface = initial_surface(labels, organ_labels, source, surface_options);
    initials.push_back({method, std::move(surface), std::chrono::duration<double>(Clock::now() - t0).count()});
    return initials.back();
  };
  std::vector<DemoResult> results;
  for (const DemoMethod method : kDemoMethods) {
    const Initial& initial = initial_for(initial_method(method));
    DemoResult r;
    r.method = method;
    const auto t0 = Clock::now();
    std::tie(r.mesh, r.iterations) = surface_of(method, initial.surface, options);
    r.seconds = initial.seconds + std::chrono::duration<double>(Clock::now() - t0).count();
    r.warnings = initial.surface.warnings;
    measure(r, initial.surface.mask, truth, options);
    results.push_back(std::move(r));
  }
  return results;
}

DemoPatient demo_patient(const geo::LabelMap& labels, const std::vector<OrganRequest>& organs, TrainedModel& model,
                         const std::vector<geo::Mesh>& truths, const std::string& source, const DemoOptions& options) {
  if (!truths.empty() && truths.size() != organs.size())
    throw InputError("demo: one true surface per organ, or none");
  DemoPatient out;
  out.hybrid = reconstruct(labels, organs, model, options.hybrid, source);
  out.organs.resize(organs.size());
  pm::parallel_for(static_cast<std::ptrdiff_t>(organs.size()), 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t k = begin; k < end; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const geo::Mesh* truth = truths.empty() ? nullptr : &truths[i];
      DemoOrgan& organ = out.organs[i];
      organ.name = organs[i].name;
      organ.label = organs[i].label;
      organ.rows = demo_organ(labels, {organs[i].label}, source, truth, options);
      const OrganReconstruction& h = out.hybrid.organs[i];
      DemoResult r;
      r.method = DemoMethod::hybrid;
      r.mesh = h.fit.mesh;
      r.iterations = h.fit.iterations_run;
      r.seconds = h.seconds();
      r.warnings = h.input.initial.warnings;
      measure(r, h.input.initial.mask, truth, options);
      organ.rows.push_back(std::move(r));
    }
  });
  return out;
}

Json to_json(const DemoResult& result) {
  Json j = to_json(result.facts);
  j["surface"] = demo_method_name(result.method);
  j["iterations"] = result.iterations;
  j["seconds"] = result.seconds;
  if (result.to_truth) {
    Json d = Json::object();
    d["mean_symmetric_mm"] = result.to_truth->mean_symmetric;
    d["hd95_mm"] = result.to_truth->hd95;
    d["max_mm"] = result.to_truth->max;
    j["distance_to_truth"] = d;
  }
  Json warnings = Json::array();
  for (const auto& w : result.warnings) warnings.push_back(w);
  j["warnings"] = warnings;
  return j;
}

}  // namespace pm::recon
