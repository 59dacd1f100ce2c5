#include "recon/train/samples.h"

#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>

#include "common/error.h"
#include "common/hash.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"

namespace pm::recon::train {

namespace {

std::uint64_t case_stream(const std::string& id) {
  Hash64 h;
  h.add(id);
  return h.value();
}

// The sample of one organ input; `label_world` is the pseudo-label's surface in world mm.
Sample make_sample(const OrganInput& input, const geo::MatX3d& label_world, const geo::MatX3d& sphere,
                   const SampleOptions& options) {
  Sample s;
  s.batch = organ_batch(input, 0);
  s.structure = nn::prepare_batch(s.batch, options.k, options.cells_per_axis);
  s.base = base_vertices(options.base, sphere, input.points);
  s.label = input.frame.to_canonical(label_world);
  s.frame = input.frame;
  Rng rng(options.pseudo.fit.seed);  // as fit_template draws its target
  s.target = std::make_shared<const optim::Target>(
      make_fit_target(input.initial.mesh, &input.initial.mask, options.pseudo.fit, rng).target);
  return s;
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
  std::vector<int> refitted(groups.size(), 0), skipped(groups.size(), 0);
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
        OrganInput input = make_organ_input(labels, c.label, c.mask, options.input);
        const std::string key = pseudo_label_key(labels, c.label, options.pseudo, fingerprint);
        surfaces.label = pseudo_label(input.initial, key, c.id, options.pseudo, &refitted[static_cast<std::size_t>(g)]);
        PELVIMESH_ASSERT(surfaces.label.frame.center == input.frame.center && surfaces.label.frame.scale == input.frame.scale);
        surfaces.pseudo = geo::Mesh{surfaces.label.frame.to_world(surfaces.label.canonical), faces};
        if (!c.truth.empty()) surfaces.truth = geo::read_mesh(c.truth);
        std::vector<Sample>& samples = per_case[static_cast<std::size_t>(i)];
        samples.push_back(make_sample(input, surfaces.pseudo.V, sphere, options));
        const int variants = c.split == Split::train ? options.augment.variants : 0;
        if (variants > 0) {
          const geo::Mesh& source = surfaces.truth.F.rows() > 0 ? surfaces.truth : surfaces.pseudo;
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
              samples.push_back(make_sample(in, augmented_vertices(a, surfaces.pseudo.V), sphere, options));
              samples.back().variant = v;
            } catch (const InputError&) {
              ++skipped[static_cast<std::size_t>(g)];
            }
          }
        }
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
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace pm::recon::train
