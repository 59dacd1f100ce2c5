#include "recon/train/samples.h"

#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>

#include "common/error.h"
#include "common/hash.h"
#include "autodiff/param_file.h"
#include "common/json.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/surface_distance.h"

namespace pm::recon::train {

namespace {

namespace fs = std::filesystem;

std::uint64_t case_stream(const std::string& id) {
  Hash64 h;
  h.add(id);
  return h.value();
}

// What a sample is made of before the structure step (the part worth caching).
struct SampleData {
  int variant = 0;
  geo::MatX3d points, normals, label;  // label: the pseudo-label in world mm
  ad::Matrix<float> target_points, target_normals;
  geo::CanonicalFrame frame;
  geo::MatX3d cast;  // the cast base (HotStartBase::cast only; it needs the initial surface)
};

SampleData sample_data(const OrganInput& input, const geo::MatX3d& label_world, int variant, const geo::MatX3d& sphere,
                       const SampleOptions& options) {
  SampleData d;
  if (options.base == HotStartBase::cast) d.cast = base_vertices(options.base, sphere, input);
  d.variant = variant;
  d.points = input.points;
  d.normals = input.normals;
  d.label = label_world;
  d.frame = input.frame;
  Rng rng(options.pseudo.fit.seed);  // as fit_template draws its target
  const FitTarget t = make_fit_target(input.initial.mesh, &input.initial.mask, options.pseudo.fit, rng);
  PELVIMESH_ASSERT(t.frame.center == input.frame.center && t.frame.scale == input.frame.scale);
  d.target_points = t.target.points;
  d.target_normals = t.target.normals;
  return d;
}

Sample make_sample(const SampleData& d, const geo::MatX3d& sphere, const SampleOptions& options) {
  Sample s;
  s.variant = d.variant;
  s.batch.points = d.points;
  s.batch.normals = d.normals;
  s.batch.cloud_offsets = {0, static_cast<int>(d.points.rows())};
  s.batch.organ = {0};
  s.structure = nn::prepare_batch(s.batch, options.k, options.cells_per_axis);
  s.base = options.base == HotStartBase::cast ? d.cast : base_vertices(options.base, sphere, d.points);
  s.label = d.frame.to_canonical(d.label);
  s.frame = d.frame;
  s.target = std::make_shared<const optim::Target>(d.target_points, d.target_normals);
  return s;
}

// The key of a case's variant: variant 0 from its pseudo-label's key (mask, label, fit, fit
// code) and the input options; variant v >= 1 from variant 0's key, the case's stream and the
// augmentation options (not their count: variant v is the same for any count >= v).
std::string variant_key(const std::string& pseudo_key, const std::string& id, int v, const SampleOptions& o) {
  Hash64 h;
  h.add(kSampleCode);
  h.add(pseudo_key);
  h.add(o.input.points);
  h.add(static_cast<std::uint64_t>(o.input.seed));
  h.add(o.pseudo.fit.target_points);
  h.add(static_cast<std::uint64_t>(o.pseudo.fit.seed));
  if (o.base == HotStartBase::cast) h.add(std::string("base cast"));  // the data then hold it; others' keys unchanged
  if (v == 0) return h.hex();
  h.add(id);
  h.add(v);
  h.add(static_cast<std::uint64_t>(o.seed));
  const AugmentOptions& a = o.augment;
  for (double x : {a.max_rotation_deg, a.max_scaling, a.max_tilt_deg, a.mri.fov_mm, a.mri.slice_spacing_mm}) h.add(x);
  h.add(a.mri.matrix_i);
  h.add(a.mri.matrix_j);
  h.add(a.mri.margin_slices);
  h.add(a.supersample);
  return h.hex();
}

std::string variant_path(const SampleOptions& o, const std::string& key) {
  return (fs::path(o.pseudo.cache_dir) / "samples" / (key + ".pms")).string();
}

// A variant in the cache: its data, or the fact that it could not be made (skipped).
struct CachedVariant {
  bool found = false, skipped = false;
  SampleData data;
};

void store_variant(const std::string& path, const SampleData* d) {
  std::vector<ad::Parameter<double>> tensors;
  Json meta = Json::object();
  meta["format"] = kSampleCode;
  meta["skipped"] = d == nullptr;
  if (d) {
    meta["variant"] = d->variant;
    meta["center"] = Json::array({d->frame.center.x(), d->frame.center.y(), d->frame.center.z()});
    meta["scale"] = d->frame.scale;
    tensors.emplace_back("points", d->points);
    tensors.emplace_back("normals", d->normals);
    tensors.emplace_back("label", d->label);
    tensors.emplace_back("target_points", d->target_points.cast<double>());
    tensors.emplace_back("target_normals", d->target_normals.cast<double>());
    if (d->cast.rows() > 0) tensors.emplace_back("cast", d->cast);
  }
  std::vector<const ad::Parameter<double>*> views;
  for (const auto& t : tensors) views.push_back(&t);
  fs::create_directories(fs::path(path).parent_path());
  ad::save_parameters<double>(path, views, meta.dump());
}

// Absent or unreadable: not found (then it is made again and replaced).
CachedVariant load_variant(const std::string& path) {
  CachedVariant out;
  if (!fs::exists(path)) return out;
  try {
    const ad::ParameterFile file = ad::read_parameter_file(path);
    const Json meta = Json::parse(file.metadata, path);
    if (meta.at("format").as_string() != kSampleCode) return out;
    if (meta.at("skipped").as_bool()) {
      out.found = out.skipped = true;
      return out;
    }
    SampleData& d = out.data;
    d.variant = static_cast<int>(meta.at("variant").as_int());
    const auto& c = meta.at("center").elements();
    if (c.size() != 3) return out;
    d.frame.center = Eigen::RowVector3d(c[0].as_number(), c[1].as_number(), c[2].as_number());
    d.frame.scale = meta.at("scale").as_number();
    std::map<std::string, const ad::Matrix<double>*> by_name;
    for (const auto& t : file.tensors) by_name[t.name] = &t.value;
    auto get = [&](const std::string& name) -> const ad::Matrix<double>& {
      const auto it = by_name.find(name);
      if (it == by_name.end() || it->second->cols() != 3) throw FileError(path, "no tensor " + name);
      return *it->second;
    };
    d.points = get("points");
    d.normals = get("normals");
    d.label = get("label");
    d.target_points = get("target_points").cast<float>();
    d.target_normals = get("target_normals").cast<float>();
    if (by_name.count("cast")) d.cast = get("cast");
    out.found = true;
    return out;
  } catch (const InputError&) {
    return CachedVariant{};
  }
}

}  // namespace

PreparedSet prepare_samples(const TrainingSet& set, const std::vector<int>& cases, const std::vector<int>& slots,
                            const geo::MatX3d& sphere, const geo::MatX3i& faces, const SampleOptions& sample_options,
                            const PrepareProgress& progress) {
  PELVIMESH_ASSERT(slots.size() == cases.size());
  SampleOptions options = sample_options;
  options.pseudo.surface = options.input.surface;  // the pseudo-label is fitted to the input's surface
  const auto t0 = std::chrono::steady_clock::now();
  if (!options.pseudo.cache_dir.empty()) std::filesystem::create_directories(options.pseudo.cache_dir);
  const std::string fingerprint = fit_fingerprint(options.pseudo);
  std::vector<std::vector<int>> groups;  // positions in `cases`, by label map
  std::map<std::string, std::size_t> group_of;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    auto [it, inserted] = group_of.emplace(set.cases[static_cast<std::size_t>(cases[i])].mask, groups.size());
    if (inserted) groups.emplace_back();
    groups[it->second].push_back(static_cast<int>(i));
  }
  PreparedSet out;
  out.cases.resize(cases.size());
  out.case_of_request = cases;
  std::vector<std::vector<Sample>> per_case(cases.size());
  std::vector<int> refitted(groups.size(), 0), skipped(groups.size(), 0), cached_samples(groups.size(), 0);
  std::mutex mutex;
  int done = 0;
  pm::parallel_for(static_cast<std::ptrdiff_t>(groups.size()), 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t g = begin; g < end; ++g) {
      const auto& group = groups[static_cast<std::size_t>(g)];
      const std::string& path = set.cases[static_cast<std::size_t>(cases[static_cast<std::size_t>(group[0])])].mask;
      const geo::LabelMap labels = geo::read_label_map(path);
      for (int i : group) {
        const auto ci = static_cast<std::size_t>(cases[static_cast<std::size_t>(i)]);
        const TrainingCase& c = set.cases[ci];
        CaseSurfaces& surfaces = out.cases[static_cast<std::size_t>(i)];
        int& refits = refitted[static_cast<std::size_t>(g)];
        const std::string key = pseudo_label_key(labels, c.label, options.pseudo, fingerprint);
        const int variants = c.split == Split::train ? options.augment.variants : 0;
        const bool cache = !options.pseudo.cache_dir.empty();
        std::vector<std::string> paths;
        std::vector<CachedVariant> cached(static_cast<std::size_t>(variants) + 1);
        std::optional<PseudoLabel> label = cached_pseudo_label(key, options.pseudo, &refits);
        bool all_cached = cache && label.has_value();
        for (int v = 0; v <= variants && cache; ++v) {
          paths.push_back(variant_path(options, variant_key(key, c.id, v, options)));
          if (all_cached) cached[static_cast<std::size_t>(v)] = load_variant(paths.back());
          all_cached = all_cached && cached[static_cast<std::size_t>(v)].found;
        }
        if (all_cached) ++cached_samples[static_cast<std::size_t>(g)];
        if (!c.truth.empty() && (!all_cached || c.split != Split::train)) surfaces.truth = geo::read_mesh(c.truth);
        std::optional<OrganInput> input;
        if (!label || !cached[0].found) input = make_organ_input(labels, c.label, c.mask, options.input);
        if (!label) label = pseudo_label(input->initial, key, c.id, options.pseudo, &refits);
        const geo::MatX3d pseudo_world = label->frame.to_world(label->canonical);
        std::vector<SampleData> data;
        int skipped_here = 0;
        if (cached[0].found) {
          data.push_back(std::move(cached[0].data));
        } else {
          PELVIMESH_ASSERT(label->frame.center == input->frame.center && label->frame.scale == input->frame.scale);
          data.push_back(sample_data(*input, pseudo_world, 0, sphere, options));
          if (cache) store_variant(paths[0], &data.back());
        }
        input.reset();
        if (variants > 0) {
          const geo::Mesh pseudo_mesh{pseudo_world, faces};
          const geo::Mesh& source = surfaces.truth.F.rows() > 0 ? surfaces.truth : pseudo_mesh;
          Rng stream = Rng(options.seed).split(case_stream(c.id));
          for (int v = 1; v <= variants; ++v) {
            Rng rng = stream.split(static_cast<std::uint64_t>(v));  // drawn whether cached or not
            CachedVariant& cv = cached[static_cast<std::size_t>(v)];
            if (!cv.found && cache) cv = load_variant(paths[static_cast<std::size_t>(v)]);
            if (cv.found) {
              if (cv.skipped) ++skipped_here;
              else data.push_back(std::move(cv.data));
              continue;
            }
            const Augmentation a = draw_augmentation(source.V.colwise().mean().transpose(), options.augment, rng);
            const geo::Mesh moved{augmented_vertices(a, source.V), source.F};
            try {
              const geo::LabelMap augmented = augmented_label_map(moved, options.augment, rng);
              OrganInputOptions io = options.input;
              io.seed = options.input.seed + static_cast<std::uint64_t>(v);
              const OrganInput in = make_organ_input(augmented, 1, c.id + " (augmented)", io);
              data.push_back(sample_data(in, augmented_vertices(a, pseudo_world), v, sphere, options));
              if (cache) store_variant(paths[static_cast<std::size_t>(v)], &data.back());
            } catch (const InputError&) {
              ++skipped_here;
              if (cache) store_variant(paths[static_cast<std::size_t>(v)], nullptr);
            }
          }
        }
        if (options.labels == LabelSource::truth) {  // the ablation: labels on the true surface
          if (c.truth.empty()) throw FileError(set.source, c.id + ": truth labels need a true surface");
          if (surfaces.truth.F.rows() == 0) surfaces.truth = geo::read_mesh(c.truth);
          const Eigen::Vector3d centre = surfaces.truth.V.colwise().mean().transpose();
          Rng stream = Rng(options.seed).split(case_stream(c.id));
          std::vector<Augmentation> maps(static_cast<std::size_t>(variants) + 1);
          for (int v = 1; v <= variants; ++v) {
            Rng rng = stream.split(static_cast<std::uint64_t>(v));
            maps[static_cast<std::size_t>(v)] = draw_augmentation(centre, options.augment, rng);
          }
          for (SampleData& d : data) {
            const Augmentation& a = maps[static_cast<std::size_t>(d.variant)];
            const geo::SurfaceDistance truth(d.variant == 0 ? surfaces.truth.V : augmented_vertices(a, surfaces.truth.V),
                                             surfaces.truth.F);
            for (Eigen::Index r = 0; r < d.label.rows(); ++r)
              d.label.row(r) = truth.closest(d.label.row(r).transpose()).point.transpose();
          }
        }
        skipped[static_cast<std::size_t>(g)] += skipped_here;
        surfaces.label = std::move(*label);
        surfaces.pseudo = geo::Mesh{surfaces.label.frame.to_world(surfaces.label.canonical), faces};
        std::vector<Sample>& samples = per_case[static_cast<std::size_t>(i)];
        for (const SampleData& d : data) samples.push_back(make_sample(d, sphere, options));
        for (Sample& s : samples) {
          s.case_index = static_cast<int>(ci);
          s.organ_slot = slots[static_cast<std::size_t>(i)];
          s.batch.organ = {s.organ_slot};
        }
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
        if (progress) progress(done, static_cast<int>(cases.size()));
      }
    }
  });
  for (auto& samples : per_case)
    for (auto& s : samples) out.samples.push_back(std::move(s));
  for (const auto& c : out.cases) (c.label.from_cache ? out.pseudo_cached : out.pseudo_fitted) += 1;
  for (int r : refitted) out.pseudo_refitted += r;
  for (int s : skipped) out.variants_skipped += s;
  for (int s : cached_samples) out.samples_cached += s;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace pm::recon::train
