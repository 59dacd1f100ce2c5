#include "recon/train/pseudo_labels.h"

#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>

#include "autodiff/param_file.h"
#include "common/error.h"
#include "common/hash.h"
#include "common/json.h"
#include "common/parallel.h"
#include "geometry/io/nifti.h"

namespace pm::recon::train {

namespace fs = std::filesystem;

namespace {

void hash_fit_options(Hash64& h, const FitOptions& o) {
  h.add(o.iterations);
  h.add(o.template_level);
  h.add(o.target_points);
  const optim::ObjectiveWeights& w = o.objective.weights;
  for (double x : {w.chamfer, w.edge, w.laplacian, w.normal, w.normal_consistency, w.edge_length, w.laplacian_norm,
                   w.exclusion})
    h.add(x);
  h.add(o.objective.mesh_samples);
  h.add(o.objective.target_samples);
  h.add(static_cast<int>(o.data));
  h.add(o.final_lr_factor);
  h.add(static_cast<int>(o.coarse_from_start));
  h.add(static_cast<int>(o.optimizer));
  h.add(o.learning_rate);
  h.add(o.momentum);
  h.add(static_cast<std::uint64_t>(o.seed));
  h.add(static_cast<int>(o.start_shape));
  h.add(o.coarse_levels);
  h.add(static_cast<int>(o.untangle));
  h.add(o.untangle_every);
  h.add(o.polish_iterations);
  h.add(o.polish_lr_scale);
  h.add(o.min_native_dsc);
  h.add(o.retry_factor);
}

void hash_surface_options(Hash64& h, const InitialSurfaceOptions& o) {
  h.add(static_cast<int>(o.method));
  h.add(o.interpolation_factor);
  h.add(static_cast<int>(o.strict));
  h.add(static_cast<int>(o.remove_handles));
  h.add(o.min_voxels);
  h.add(o.bridge_gap_mm);
}

Json terms_json(const FitLogRow& r) {
  Json j = Json::object();
  j["total"] = r.total;
  j["chamfer"] = r.chamfer;
  j["edge"] = r.edge;
  j["laplacian"] = r.laplacian;
  j["normal"] = r.normal;
  return j;
}

std::string cache_path(const PseudoLabelOptions& options, const std::string& key) {
  return (fs::path(options.cache_dir) / (key + ".pmpl")).string();
}

PseudoLabel read_cached(const std::string& path, const std::string& key, int vertices) {
  const ad::ParameterFile file = ad::read_parameter_file(path);
  if (file.tensors.size() != 1 || file.tensors[0].name != "canonical" || file.tensors[0].value.rows() != vertices ||
      file.tensors[0].value.cols() != 3)
    throw FileError(path, "not a pseudo-label of this template");
  const Json meta = Json::parse(file.metadata, path);
  PseudoLabel pl;
  try {
    if (meta.at("format").as_string() != kPseudoLabelCode) throw InputError("another pseudo-label format");
    const auto& c = meta.at("frame").at("center").elements();
    if (c.size() != 3) throw InputError("frame centre is not a 3-vector");
    pl.frame.center = Eigen::RowVector3d(c[0].as_number(), c[1].as_number(), c[2].as_number());
    pl.frame.scale = meta.at("frame").at("scale").as_number();
    const Json& t = meta.at("final_terms");
    pl.final_terms.total = t.at("total").as_number();
    pl.final_terms.chamfer = t.at("chamfer").as_number();
    pl.final_terms.edge = t.at("edge").as_number();
    pl.final_terms.laplacian = t.at("laplacian").as_number();
    pl.final_terms.normal = t.at("normal").as_number();
    pl.self_intersections = static_cast<int>(meta.at("self_intersections").as_int());
  } catch (const FileError&) {
    throw;
  } catch (const InputError& e) {
    throw FileError(path, e.what());
  }
  pl.canonical = file.tensors[0].value;
  pl.from_cache = true;
  pl.key = key;
  return pl;
}

// An ellipsoid (semi-axes 20, 14, 10 mm) on 2 x 2 x 4 mm voxels: a small staircase.
geo::Mask fingerprint_mask() {
  Eigen::Matrix4d affine = Eigen::Matrix4d::Identity();
  affine(0, 0) = 2.0;
  affine(1, 1) = 2.0;
  affine(2, 2) = 4.0;
  affine.block<3, 1>(0, 3) = Eigen::Vector3d(-26, -20, -16);
  geo::Mask m({27, 21, 9}, affine, 0);
  for (int k = 0; k < 9; ++k)
    for (int j = 0; j < 21; ++j)
      for (int i = 0; i < 27; ++i) {
        const Eigen::Vector3d p = m.world(i, j, k);
        const double r = (p.x() / 20) * (p.x() / 20) + (p.y() / 14) * (p.y() / 14) + (p.z() / 10) * (p.z() / 10);
        m.at(i, j, k) = r <= 1.0 ? 1 : 0;
      }
  return m;
}

}  // namespace

std::string fit_fingerprint(const PseudoLabelOptions& options) {
  FitOptions o = options.fit;
  o.iterations = std::min(o.iterations, 40);
  o.template_level = 2;
  o.coarse_levels = std::min(o.coarse_levels, 1);
  o.target_points = std::min(o.target_points, 500);
  o.objective.mesh_samples = std::min(o.objective.mesh_samples, 500);
  o.log_every = 0;
  o.log_observer = nullptr;
  const InitialSurface initial = initial_surface(fingerprint_mask(), "fingerprint", options.surface);
  const FitResult fit = fit_template(initial.mesh, o, &initial.mask);
  Hash64 h;
  h.add(kPseudoLabelCode);
  h.add_raw(fit.canonical.V.data(), sizeof(double) * static_cast<std::size_t>(fit.canonical.V.size()));
  h.add_raw(initial.mesh.V.data(), sizeof(double) * static_cast<std::size_t>(initial.mesh.V.size()));
  h.add(fit.final_terms.total);
  return h.hex();
}

std::string pseudo_label_key(const geo::LabelMap& labels, int label, const PseudoLabelOptions& options,
                             const std::string& fingerprint) {
  Hash64 h;
  h.add(kPseudoLabelCode);
  h.add(fingerprint);
  for (int d : labels.dims) h.add(d);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) h.add(labels.voxel_to_world(r, c));
  h.add_bytes(labels.data);
  h.add(label);
  hash_fit_options(h, options.fit);
  hash_surface_options(h, options.surface);
  return h.hex();
}

std::optional<PseudoLabel> cached_pseudo_label(const std::string& key, const PseudoLabelOptions& options, int* refitted) {
  if (options.cache_dir.empty()) return std::nullopt;
  const std::string path = cache_path(options, key);
  if (!fs::exists(path)) return std::nullopt;
  try {
    return read_cached(path, key, 10 * (1 << (2 * options.fit.template_level)) + 2);
  } catch (const FileError&) {
    if (refitted) ++*refitted;  // damaged or stale: fit again and replace it
    return std::nullopt;
  }
}

PseudoLabel pseudo_label(const InitialSurface& initial, const std::string& key, const std::string& id,
                         const PseudoLabelOptions& options, int* refitted) {
  if (std::optional<PseudoLabel> cached = cached_pseudo_label(key, options, refitted)) return std::move(*cached);
  const std::string path = options.cache_dir.empty() ? std::string() : cache_path(options, key);
  FitOptions fit_options = options.fit;
  fit_options.log_every = 0;
  const FitResult fit = fit_template(initial.mesh, fit_options, &initial.mask);
  PseudoLabel pl;
  pl.canonical = fit.canonical.V;
  pl.frame = fit.frame;
  pl.final_terms = fit.final_terms;
  pl.self_intersections = fit.self_intersections;
  pl.seconds = fit.seconds;
  pl.key = key;
  if (!path.empty()) {
    Json meta = Json::object();
    meta["format"] = kPseudoLabelCode;
    meta["case"] = id;
    meta["frame"] = Json::object();
    meta["frame"]["center"] = Json::array({pl.frame.center.x(), pl.frame.center.y(), pl.frame.center.z()});
    meta["frame"]["scale"] = pl.frame.scale;
    meta["final_terms"] = terms_json(pl.final_terms);
    meta["self_intersections"] = pl.self_intersections;
    meta["iterations"] = fit.iterations_run;
    if (fit.retry.ran) {  // FitOptions::min_native_dsc
      meta["retry_first_native_dsc"] = fit.retry.first_native_dsc;
      meta["retry_kept"] = fit.retry.kept;
    }
    meta["seconds"] = fit.seconds;
    const ad::Parameter<double> p("canonical", pl.canonical);
    ad::save_parameters<double>(path, {&p}, meta.dump());
  }
  return pl;
}

PseudoLabelRun make_pseudo_labels(const TrainingSet& set, const std::vector<int>& cases,
                                  const PseudoLabelOptions& options, const PseudoLabelProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!options.cache_dir.empty()) fs::create_directories(options.cache_dir);
  const std::string fingerprint = fit_fingerprint(options);
  // Cases grouped by label map, in order of first appearance.
  std::vector<std::vector<int>> groups;  // positions in `cases`
  std::map<std::string, std::size_t> group_of;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string& mask = set.cases[static_cast<std::size_t>(cases[i])].mask;
    auto [it, inserted] = group_of.emplace(mask, groups.size());
    if (inserted) groups.emplace_back();
    groups[it->second].push_back(static_cast<int>(i));
  }
  PseudoLabelRun run;
  run.labels.resize(cases.size());
  std::vector<int> refitted(groups.size(), 0);
  std::mutex mutex;
  int done = 0;
  pm::parallel_for(static_cast<std::ptrdiff_t>(groups.size()), 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t g = begin; g < end; ++g) {
      const auto& group = groups[static_cast<std::size_t>(g)];
      const std::string& mask = set.cases[static_cast<std::size_t>(cases[static_cast<std::size_t>(group[0])])].mask;
      const geo::LabelMap labels = geo::read_label_map(mask);
      for (int i : group) {
        const TrainingCase& c = set.cases[static_cast<std::size_t>(cases[static_cast<std::size_t>(i)])];
        const InitialSurface initial = initial_surface(labels, {c.label}, c.mask, options.surface);
        const std::string key = pseudo_label_key(labels, c.label, options, fingerprint);
        PseudoLabel pl = pseudo_label(initial, key, c.id, options, &refitted[static_cast<std::size_t>(g)]);
        const bool cached = pl.from_cache;
        run.labels[static_cast<std::size_t>(i)] = std::move(pl);
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
        if (progress) progress(done, static_cast<int>(cases.size()), cached);
      }
    }
  });
  for (const auto& pl : run.labels) (pl.from_cache ? run.cached : run.fitted) += 1;
  for (int r : refitted) run.refitted += r;
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

}  // namespace pm::recon::train
