#include "recon/demo.h"

#include <chrono>

#include "geometry/smoothing.h"
#include "recon/initial_surface.h"

namespace pm::recon {

const char* demo_method_name(DemoMethod method) {
  switch (method) {
    case DemoMethod::marching_cubes: return "marching_cubes";
    case DemoMethod::marching_cubes_taubin: return "marching_cubes_taubin";
    case DemoMethod::slice_interpolation: return "slice_interpolation";
    case DemoMethod::fit: return "fit";
  }
  return "?";
}

namespace {

SurfaceMethod initial_method(DemoMethod method) {
  switch (method) {
    case DemoMethod::marching_cubes:
    case DemoMethod::marching_cubes_taubin: return SurfaceMethod::marching_cubes;
    case DemoMethod::slice_interpolation: return SurfaceMethod::slice_interpolation;
    case DemoMethod::fit: return default_fit_target;
  }
  return SurfaceMethod::marching_cubes;
}

geo::Mesh surface_of(DemoMethod method, const InitialSurface& initial, const DemoOptions& options) {
  switch (method) {
    case DemoMethod::marching_cubes:
    case DemoMethod::slice_interpolation: return initial.mesh;
    case DemoMethod::marching_cubes_taubin: return geo::smooth(initial.mesh, geo::Smoother::taubin);
    case DemoMethod::fit: return fit_template(initial.mesh, options.fit, &initial.mask).mesh;
  }
  return initial.mesh;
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
    r.mesh = surface_of(method, initial.surface, options);
    r.seconds = initial.seconds + std::chrono::duration<double>(Clock::now() - t0).count();
    r.facts = surface_facts(r.mesh, initial.surface.mask);
    r.warnings = initial.surface.warnings;
    if (truth) {
      Rng rng(options.distance_seed);
      r.to_truth = geo::surface_distances(r.mesh, *truth, options.distance_samples, rng);
    }
    results.push_back(std::move(r));
  }
  return results;
}

Json to_json(const DemoResult& result) {
  Json j = to_json(result.facts);
  j["surface"] = demo_method_name(result.method);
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
