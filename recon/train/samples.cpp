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
};

SampleData sample_data(const OrganInput& input, const geo::MatX3d& label_world, int variant, const SampleOptions& options) {
  SampleData d;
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
  s.base = base_vertices(options.base, sphere, d.points);
  s.label = d.frame.to_canonical(d.label);
  s.frame = d.frame;
  s.target = std::make_shared<const optim::Target>(d.target_points, d.target_normals);
  return s;
}

// The key of a case's samples: its pseudo-label's key (mask, label, fit, fit code) and everything
// else a sample depends on.
std::string sample_key(const std::string& pseudo_key, const std::string& id, bool augmented, const SampleOptions& o) {
  Hash64 h;
  h.add(kSampleCode);
  h.add(pseudo_key);
  h.add(o.input.points);
  h.add(static_cast<std::uint64_t>(o.input.seed));
  h.add(o.pseudo.fit.target_points);
  h.add(static_cast<std::uint64_t>(o.pseudo.fit.seed));
  h.add(static_cast<int>(augmented));
  if (augmented) {
    h.add(id);  // the augmentation stream
    h.add(static_cast<std::uint64_t>(o.seed));
    const AugmentOptions& a = o.augment;
    h.add(a.variants);
    for (double x : {a.max_rotation_deg, a.max_scaling, a.max_tilt_deg, a.mri.fov_mm, a.mri.slice_spacing_mm}) h.add(x);
    h.add(a.mri.matrix_i);
    h.add(a.mri.matrix_j);
    h.add(a.mri.margin_slices);
    h.add(a.supersample);
  }
  return h.hex();
}

std::string sample_path(const SampleOptions& o, const std::string& key) {
  return (fs::path(o.pseudo.cache_dir) / "samples" / (key + ".pms")).string();
}

void store_samples(const std::string& path, const std::vector<SampleData>& data, int skipped) {
  std::vector<ad::Parameter<double>> tensors;
  Json meta = Json::object();
  meta["format"] = kSampleCode;
  meta["skipped"] = skipped;
  Json variants = Json::array();
  for (const SampleData& d : data) {
    const std::string v = "v" + std::to_string(d.variant) + "/";
    tensors.emplace_back(v + "points", d.points);
    tensors.emplace_back(v + "normals", d.normals);
    tensors.emplace_back(v + "label", d.label);
    tensors.emplace_back(v + "target_points", d.target_points.cast<double>());
    tensors.emplace_back(v + "target_normals", d.target_normals.cast<double>());
    Json j = Json::object();
    j["variant"] = d.variant;
    j["center"] = Json::array({d.frame.center.x(), d.frame.center.y(), d.frame.center.z()});
    j["scale"] = d.frame.scale;
    variants.push_back(j);
  }
  meta["variants"] = variants;
  std::vector<const ad::Parameter<double>*> views;
  for (const auto& t : tensors) views.push_back(&t);
  fs::create_directories(fs::path(path).parent_path());
  ad::save_parameters<double>(path, views, meta.dump());
}

// The cached samples of a case, or nothing when absent or unreadable (then they are remade).
std::optional<std::vector<SampleData>> load_samples(const std::string& path, int* skipped) {
  if (!fs::exists(path)) return std::nullopt;
  try {
    const ad::ParameterFile file = ad::read_parameter_file(path);
    std::map<std::string, const ad::NamedTensor*> by_name;
    for (const auto& t : file.tensors) by_name[t.name] = &t;
    const Json meta = Json::parse(file.metadata, path);
    if (meta.at("format").as_string() != kSampleCode) return std::nullopt;
    std::vector<SampleData> out;
    for (const Json& j : meta.at("variants").elements()) {
      SampleData d;
      d.variant = static_cast<int>(j.at("variant").as_int());
      const auto& c = j.at("center").elements();
      if (c.size() != 3) return std::nullopt;
      d.frame.center = Eigen::RowVector3d(c[0].as_number(), c[1].as_number(), c[2].as_number());
      d.frame.scale = j.at("scale").as_number();
      const std::string v = "v" + std::to_string(d.variant) + "/";
      auto get = [&](const std::string& name) -> const ad::Matrix<double>& {
        const auto it = by_name.find(v + name);
        if (it == by_name.end() || it->second->value.cols() != 3) throw FileError(path, "no tensor " + v + name);
        return it->second->value;
      };
      d.points = get("points");
      d.normals = get("normals");
      d.label = get("label");
      d.target_points = get("target_points").cast<float>();
      d.target_normals = get("target_normals").cast<float>();
      out.push_back(std::move(d));
    }
    *skipped = static_cast<int>(meta.at("skipped").as_int());
    return out;
  } catch (const InputError&) {
    return std::nullopt;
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
        const std::string path = cache ? sample_path(options, sample_key(key, c.id, variants > 0, options)) : "";
        int skipped_here = 0;
        std::optional<PseudoLabel> label = cached_pseudo_label(key, options.pseudo, &refits);
        std::optional<std::vector<SampleData>> data;
        if (label && cache) data = load_samples(path, &skipped_here);
        if (data) ++cached_samples[static_cast<std::size_t>(g)];
        if (!c.truth.empty() && (!data || c.split != Split::train)) surfaces.truth = geo::read_mesh(c.truth);
        if (!data) {  // make them (and the pseudo-label when it is not cached)
          const OrganInput input = make_organ_input(labels, c.label, c.mask, options.input);
          if (!label) label = pseudo_label(input.initial, key, c.id, options.pseudo, &refits);
          PELVIMESH_ASSERT(label->frame.center == input.frame.center && label->frame.scale == input.frame.scale);
          const geo::MatX3d pseudo_world = label->frame.to_world(label->canonical);
          data.emplace();
          data->push_back(sample_data(input, pseudo_world, 0, options));
          if (variants > 0) {
            const geo::Mesh pseudo_mesh{pseudo_world, faces};
            const geo::Mesh& source = surfaces.truth.F.rows() > 0 ? surfaces.truth : pseudo_mesh;
            Rng stream = Rng(options.seed).split(case_stream(c.id));
            const Eigen::Vector3d centre = source.V.colwise().mean().transpose();
            for (int v = 1; v <= variants; ++v) {
              Rng rng = stream.split(static_cast<std::uint64_t>(v));
              const Augmentation a = draw_augmentation(centre, options.augment, rng);
              const geo::Mesh moved{augmented_vertices(a, source.V), source.F};
              try {
                const geo::LabelMap augmented = augmented_label_map(moved, options.augment, rng);
                OrganInputOptions io = options.input;
                io.seed = options.input.seed + static_cast<std::uint64_t>(v);
                const OrganInput in = make_organ_input(augmented, 1, c.id + " (augmented)", io);
                data->push_back(sample_data(in, augmented_vertices(a, pseudo_world), v, options));
              } catch (const InputError&) {
                ++skipped_here;
              }
            }
          }
          if (cache) store_samples(path, *data, skipped_here);
        }
        skipped[static_cast<std::size_t>(g)] += skipped_here;
        surfaces.label = std::move(*label);
        surfaces.pseudo = geo::Mesh{surfaces.label.frame.to_world(surfaces.label.canonical), faces};
        std::vector<Sample>& samples = per_case[static_cast<std::size_t>(i)];
        for (const SampleData& d : *data) samples.push_back(make_sample(d, sphere, options));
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
