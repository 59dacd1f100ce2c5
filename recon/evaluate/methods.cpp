#include "recon/evaluate/methods.h"

#include <chrono>
#include <sstream>
#include <utility>

#include "common/error.h"
#include "geometry/icosphere.h"
#include "recon/reconstruct.h"

namespace pm::eval {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string input_key(const recon::OrganInputOptions& o) {
  std::ostringstream s;
  s << static_cast<int>(o.surface.method) << ' ' << o.surface.interpolation_factor << ' ' << o.surface.strict << ' '
    << o.surface.remove_handles << ' ' << o.surface.min_voxels << ' ' << o.points << ' ' << o.seed;
  return s.str();
}

bool same_surface_options(const recon::InitialSurfaceOptions& a, const recon::InitialSurfaceOptions& b) {
  return a.method == b.method && a.interpolation_factor == b.interpolation_factor && a.strict == b.strict &&
         a.remove_handles == b.remove_handles && a.min_voxels == b.min_voxels;
}

recon::InitialSurfaceOptions surface_options(recon::SurfaceMethod method) {
  recon::InitialSurfaceOptions o;
  o.method = method;
  return o;
}

// A fit with a curve point every `every` iterations (and at the end) against the reference.
recon::FitResult logged_fit(const recon::InitialSurface& initial, recon::FitOptions fit, const geo::MatX3d* start,
                            const Reference& ref, const MethodOptions& options, std::vector<CurvePoint>& curve) {
  std::vector<CurvePoint> first_run;  // a retry below the native DSC starts again at iteration 0
  if (options.curve_every > 0 && ref.truth) {
    fit.log_every = options.curve_every;
    fit.log_observer = [&](int iteration, const geo::Mesh& world) {
      if (iteration == 0 && !curve.empty()) first_run = std::exchange(curve, {});
      curve.push_back(measure_curve_point(iteration, world, ref, options.measure));
    };
  }
  recon::FitResult result = recon::fit_template(initial.mesh, fit, &initial.mask, start);
  if (result.retry.ran && !result.retry.kept) curve = std::move(first_run);  // the curve of the surface kept
  return result;
}

}  // namespace

std::vector<MethodSpec> available_methods(bool main_model, const std::vector<std::string>& ablations) {
  std::vector<MethodSpec> m;
  m.push_back({"mc", MethodKind::marching_cubes, geo::Smoother::none, ""});
  m.push_back({"laplacian", MethodKind::smoothed, geo::Smoother::laplacian, ""});
  m.push_back({"taubin", MethodKind::smoothed, geo::Smoother::taubin, ""});
  m.push_back({"hc", MethodKind::smoothed, geo::Smoother::hc, ""});
  m.push_back({"wsinc", MethodKind::smoothed, geo::Smoother::windowed_sinc, ""});
  m.push_back({"interp", MethodKind::slice_interpolation, geo::Smoother::none, ""});
  m.push_back({"cold", MethodKind::cold_fit, geo::Smoother::none, ""});
  if (main_model) {
    m.push_back({"network", MethodKind::network, geo::Smoother::none, ""});
    m.push_back({"hybrid", MethodKind::hybrid, geo::Smoother::none, ""});
    m.push_back({"hot", MethodKind::refined, geo::Smoother::none, ""});
  }
  for (const std::string& a : ablations) m.push_back({a, MethodKind::network, geo::Smoother::none, a});
  return m;
}

std::vector<MethodSpec> select_methods(const std::string& list, bool main_model, const std::vector<std::string>& ablations) {
  const std::vector<MethodSpec> all = available_methods(main_model, ablations);
  if (list.empty() || list == "all") return all;
  std::vector<std::string> names;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    bool known = false;
    for (const MethodSpec& m : all) known = known || m.name == item;
    if (!known) {
      if (item == "network" || item == "hybrid" || item == "hot") throw UsageError("--methods: '" + item + "' needs a model (--model)");
      std::string names_known;
      for (const MethodSpec& m : all) names_known += (names_known.empty() ? "" : ", ") + m.name;
      throw UsageError("--methods: unknown method '" + item + "' (known: " + names_known + ")");
    }
    names.push_back(item);
  }
  std::vector<MethodSpec> chosen;
  for (const MethodSpec& m : all)
    for (const std::string& n : names)
      if (m.name == n) {
        chosen.push_back(m);
        break;
      }
  return chosen;
}

recon::TrainedModel& Models::get(const std::string& name) {
  if (name.empty()) {
    if (!main) throw InternalError("evaluate: no main model");
    return *main;
  }
  const auto it = ablations.find(name);
  if (it == ablations.end() || !it->second) throw InternalError("evaluate: no ablation model " + name);
  return *it->second;
}

std::string Models::checksum(const std::string& name) const {
  if (name.empty()) return main ? main->checksum : "";
  const auto it = ablations.find(name);
  return it == ablations.end() || !it->second ? "" : it->second->checksum;
}

OrganData::OrganData(const geo::LabelMap& labels, int label, std::string source, const geo::Mesh* truth)
    : labels_(labels), label_(label), source_(std::move(source)), truth_(truth) {}

const recon::InitialSurface& OrganData::marching_cubes() {
  if (!mc_) {
    const auto t0 = Clock::now();
    mc_ = recon::initial_surface(labels_, {label_}, source_, surface_options(recon::SurfaceMethod::marching_cubes));
    mc_seconds_ = since(t0);
  }
  return *mc_;
}

const recon::InitialSurface& OrganData::interpolated() {
  if (!interpolated_) {
    const auto t0 = Clock::now();
    interpolated_ = recon::initial_surface(labels_, {label_}, source_, surface_options(recon::SurfaceMethod::slice_interpolation));
    interpolated_seconds_ = since(t0);
  }
  return *interpolated_;
}

const recon::OrganInput& OrganData::network_input(const recon::TrainedModel& model) {
  const recon::OrganInputOptions options = model.input_options();
  const std::string key = input_key(options);
  auto it = inputs_.find(key);
  if (it == inputs_.end()) {
    // Reuse an initial surface already made with the same options (its time is charged once).
    const auto t0 = Clock::now();
    recon::InitialSurface initial =
        same_surface_options(options.surface, surface_options(recon::SurfaceMethod::slice_interpolation)) ? interpolated()
        : same_surface_options(options.surface, surface_options(recon::SurfaceMethod::marching_cubes))
            ? marching_cubes()
            : recon::initial_surface(labels_, {label_}, source_, options.surface);
    it = inputs_.emplace(key, recon::make_organ_input(std::move(initial), options)).first;
    input_seconds_[key] = since(t0);
  }
  return it->second;
}

const Reference& OrganData::reference() {
  if (!reference_) reference_ = make_reference(truth_, marching_cubes().mesh, marching_cubes().mask);
  return *reference_;
}

double OrganData::setup_seconds(const MethodSpec& method, const Models& models) const {
  switch (method.kind) {
    case MethodKind::marching_cubes:
    case MethodKind::smoothed: return mc_seconds_;
    case MethodKind::slice_interpolation:
    case MethodKind::cold_fit: return interpolated_seconds_;
    case MethodKind::hybrid: return 0;  // reconstruct makes its own inputs, timed in its runs
    case MethodKind::network:
    case MethodKind::refined: {
      const auto it = models.ablations.find(method.model);
      const recon::TrainedModel* m = method.model.empty() ? models.main.get() : it == models.ablations.end() ? nullptr : it->second.get();
      if (!m) return 0;
      const auto s = input_seconds_.find(input_key(m->input_options()));
      return s == input_seconds_.end() ? 0 : s->second;
    }
  }
  return 0;
}

MethodRun run_method(const MethodSpec& method, OrganData& organ, const std::string& organ_name, Models& models,
                     const MethodOptions& options) {
  MethodRun run;
  switch (method.kind) {
    case MethodKind::marching_cubes: {
      const recon::InitialSurface& mc = organ.marching_cubes();
      const auto t1 = Clock::now();
      run.mesh = mc.mesh;
      run.seconds = since(t1);
      return run;
    }
    case MethodKind::smoothed: {
      const recon::InitialSurface& mc = organ.marching_cubes();
      const auto t1 = Clock::now();
      run.mesh = geo::smooth(mc.mesh, method.smoother);
      run.seconds = since(t1);
      run.ls_before = organ.reference().frame.to_canonical(mc.mesh.V);
      return run;
    }
    case MethodKind::slice_interpolation:
      run.mesh = organ.interpolated().mesh;  // all of its time is setup_seconds
      return run;
    case MethodKind::cold_fit: {
      const recon::InitialSurface& initial = organ.interpolated();
      const Reference& ref = organ.reference();
      const auto t1 = Clock::now();
      const recon::FitResult fitted = logged_fit(initial, options.fit, nullptr, ref, options, run.curve);
      run.mesh = fitted.mesh;
      run.iterations = fitted.iterations_run;
      run.seconds = since(t1);
      run.ls_before = geo::icosphere(options.fit.template_level).V;
      return run;
    }
    case MethodKind::hybrid: throw InternalError("evaluate: hybrid rows come from run_hybrid");
    case MethodKind::network:
    case MethodKind::refined: {
      recon::TrainedModel& model = models.get(method.model);
      const recon::OrganInput& input = organ.network_input(model);
      const Reference& ref = organ.reference();
      const auto t1 = Clock::now();
      const geo::MatX3d start = recon::predict_canonical(model, input, recon::organ_slot(model, organ_name));
      const geo::Mesh sphere = geo::icosphere(model.template_level);  // the template, in vertex order
      if (method.kind == MethodKind::network) {
        run.mesh = geo::Mesh{input.frame.to_world(start), sphere.F};
      } else {
        recon::FitOptions fit = recon::hot_start_refinement(options.fit.iterations);
        fit.target_points = options.fit.target_points;
        fit.seed = options.fit.seed;
        fit.template_level = model.template_level;
        const recon::FitResult fitted = logged_fit(input.initial, fit, &start, ref, options, run.curve);
        run.mesh = fitted.mesh;
        run.iterations = fitted.iterations;
      }
      run.seconds = since(t1);
      run.ls_before = sphere.V;
      return run;
    }
  }
  throw InternalError("evaluate: unknown method kind");
}

HybridRuns run_hybrid(const MethodSpec& method, const geo::LabelMap& labels, const std::vector<OrganCase>& organs,
                      std::vector<OrganData*> data, const std::string& source, Models& models, const MethodOptions& options) {
  HybridRuns out;
  out.runs.resize(organs.size());
  out.errors.resize(organs.size());
  recon::TrainedModel& model = models.get(method.model);
  std::vector<recon::OrganRequest> requests;
  std::vector<std::size_t> index;  // request -> organ
  for (std::size_t o = 0; o < organs.size(); ++o) {
    try {
      data[o]->network_input(model);
      data[o]->reference();
      requests.push_back({organs[o].organ, organs[o].label});
      index.push_back(o);
    } catch (const InputError& e) {
      out.errors[o] = e.what();
    }
  }
  if (requests.empty()) return out;
  recon::ReconstructOptions ro;
  ro.refine = recon::hot_start_refinement(options.hybrid_iterations);
  ro.refine.target_points = options.fit.target_points;
  ro.refine.seed = options.fit.seed;
  ro.extended_iterations = options.fit.iterations;  // a far start gets the cold fit's iterations
  try {
    const recon::Reconstruction r = recon::reconstruct(labels, requests, model, ro, source);
    const geo::MatX3d sphere = geo::icosphere(model.template_level).V;
    for (std::size_t k = 0; k < r.organs.size(); ++k) {
      const recon::OrganReconstruction& o = r.organs[k];
      MethodRun run;
      run.mesh = o.fit.mesh;
      run.iterations = o.fit.iterations_run;
      run.ls_before = sphere;
      run.seconds = o.seconds() + r.seconds_contacts / static_cast<double>(r.organs.size());
      out.runs[index[k]] = std::move(run);
    }
  } catch (const InputError& e) {
    for (std::size_t o : index) out.errors[o] = e.what();
  }
  return out;
}

}  // namespace pm::eval
