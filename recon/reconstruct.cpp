#include "recon/reconstruct.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_measures.h"
#include "geometry/metrics.h"
#include "geometry/morphology.h"
#include "geometry/slice_interpolation.h"
#include "geometry/surface_contacts.h"

namespace pm::recon {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// World box of a mask's foreground voxel centres, padded by `pad` mm.
geo::BoundingBox mask_box(const geo::Mask& mask, double pad) {
  const geo::VoxelBox v = geo::bounding_box(mask);
  geo::BoundingBox box{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = mask.world(c & 1 ? v.end[0] - 1 : v.begin[0], c & 2 ? v.end[1] - 1 : v.begin[1],
                                         c & 4 ? v.end[2] - 1 : v.begin[2]);
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  box.min.array() -= pad;
  box.max.array() += pad;
  return box;
}

// body(i) for i in [0, n), one organ per task. Each organ is isolated: a thread waiting inside
// it (at the end of a nested parallel loop) does not start another organ on its stack, which would
// make the first organ wait for the second and count its time.
template <class F>
void for_each_organ(int n, F&& body) {
  pm::parallel_for(n, 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t i = begin; i < end; ++i) pm::isolate([&] { body(static_cast<int>(i)); });
  });
}

bool overlap(const geo::BoundingBox& a, const geo::BoundingBox& b) {
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

void validate(const std::vector<OrganRequest>& organs, const ReconstructOptions& options) {
  if (organs.empty()) throw InputError("reconstruct: no organ requested");
  std::set<std::string> names;
  std::set<int> labels;
  for (const auto& o : organs) {
    if (!names.insert(o.name).second) throw InputError("reconstruct: organ '" + o.name + "' requested twice");
    if (!labels.insert(o.label).second) throw InputError("reconstruct: label " + std::to_string(o.label) + " requested twice");
  }
  if (options.refine.iterations < 0) throw InputError("reconstruct: iterations must be >= 0");
  if (!(options.contact_margin_mm >= 0)) throw InputError("reconstruct: the contact margin must be >= 0");
  if (!(options.far_start_voxels >= 0)) throw InputError("reconstruct: far_start_voxels must be >= 0");
  if (!(options.far_start_hd95_voxels >= 0)) throw InputError("reconstruct: far_start_hd95_voxels must be >= 0");
  if (!(options.min_native_dsc >= 0)) throw InputError("reconstruct: min_native_dsc must be >= 0");
  if (options.extended_iterations < 0) throw InputError("reconstruct: extended_iterations must be >= 0");
}

// How far the network's start is from the data: the mean symmetric distance and the symmetric
// HD95 (mm) between the start surface and the initial surface, from area-uniform samples on both
// (seeded: the same figures whatever the thread count).
constexpr int start_distance_samples = 5000;
void measure_start(OrganReconstruction& o, const geo::MatX3i& template_faces, std::uint64_t seed) {
  const geo::Mesh start{o.input.frame.to_world(o.start), template_faces};
  Rng rng(seed);
  const geo::SurfaceDistances d = geo::surface_distances(start, o.input.initial.mesh, start_distance_samples, rng);
  o.start_distance_mm = d.mean_symmetric;
  o.start_hd95_mm = d.hd95;
}

// The refinement's budget for one organ: extended when the start is farther from the data than
// far_start_voxels voxels on average or far_start_hd95_voxels at its 95th percentile (a voxel:
// cbrt of its volume; METHOD.md's masks are anisotropic, so one length for the voxel); never for
// the network alone or when it would shorten the refinement. A threshold of 0 is not applied.
void choose_schedule(OrganReconstruction& o, const ReconstructOptions& options) {
  const double voxel = std::cbrt(o.input.initial.mask.voxel_volume());
  const bool any_rule = options.far_start_voxels > 0 || options.far_start_hd95_voxels > 0 || options.min_native_dsc > 0 ||
                        options.extend_folded;
  const bool can_extend =
      any_rule && options.refine.iterations > 0 && options.extended_iterations > options.refine.iterations;
  o.can_extend = can_extend;
  o.far_start_mm = can_extend ? options.far_start_voxels * voxel : 0;
  o.far_start_hd95_mm = can_extend ? options.far_start_hd95_voxels * voxel : 0;
  if (o.far_start_mm > 0 && o.start_distance_mm > o.far_start_mm) o.extended_by = ExtendedBy::start_mean;
  else if (o.far_start_hd95_mm > 0 && o.start_hd95_mm > o.far_start_hd95_mm) o.extended_by = ExtendedBy::start_hd95;
  o.schedule = o.extended_by != ExtendedBy::none ? RefineSchedule::extended : RefineSchedule::hot;
}

}  // namespace

FitOptions hot_start_refinement(int iterations) {
  FitOptions o;
  o.iterations = iterations;
  o.coarse_levels = 0;  // ignored with a start; said for the reader
  o.final_lr_factor = 0.1;  // docs/reconstruct.md: closer than a constant rate, measured
  o.min_native_dsc = 0;     // reconstruct's own rule (ReconstructOptions::min_native_dsc) decides
  return o;
}

const char* schedule_name(RefineSchedule schedule) {
  switch (schedule) {
    case RefineSchedule::hot: return "hot";
    case RefineSchedule::extended: return "extended";
    case RefineSchedule::cold: return "cold";
  }
  return "";
}

const char* extended_by_name(ExtendedBy reason) {
  switch (reason) {
    case ExtendedBy::none: return "";
    case ExtendedBy::start_mean: return "start_mean";
    case ExtendedBy::start_hd95: return "start_hd95";
    case ExtendedBy::native_dsc: return "native_dsc";
    case ExtendedBy::folded: return "folded";
  }
  return "";
}

bool Reconstruction::fe_ready() const {
  for (const auto& o : organs)
    if (!o.report.fe_ready()) return false;
  for (const auto& c : contacts)
    if (c.crossing_pairs > 0 || c.contained) return false;
  return true;
}

Reconstruction reconstruct(const geo::LabelMap& labels, const std::vector<OrganRequest>& organs, TrainedModel& model,
                           const ReconstructOptions& options, const std::string& source) {
  validate(organs, options);
  const int n = static_cast<int>(organs.size());
  Reconstruction out;
  out.organs.resize(static_cast<std::size_t>(n));

  // 1. Inputs, organ by organ in parallel; the network's hot starts one organ after the other on
  //    this thread (each pass is parallel inside, and the passes reuse one another's memory: a
  //    pass on fresh memory costs 6x a warm one, mostly page faults, docs/reconstruct.md); how far
  //    each start is from its data, and so its refinement's budget.
  const geo::MatX3i template_faces = geo::icosphere(model.template_level).F;
  for_each_organ(n, [&](int i) {
    OrganReconstruction& o = out.organs[static_cast<std::size_t>(i)];
    o.name = organs[static_cast<std::size_t>(i)].name;
    o.label = organs[static_cast<std::size_t>(i)].label;
    const auto t0 = Clock::now();
    OrganInputOptions input_options = model.input_options(options.seed);
    input_options.surface.max_voxels = options.max_voxels;
    o.input = make_organ_input(labels, o.label, source, input_options);
    o.seconds_input = seconds_since(t0);
  });
  for (OrganReconstruction& o : out.organs) {
    const auto t0 = Clock::now();
    o.slot = organ_slot(model, o.name);
    o.known = o.slot != unknown_slot(model);
    o.start = predict_canonical(model, o.input, o.slot);
    o.seconds_network = seconds_since(t0);
  }
  for_each_organ(n, [&](int i) {
    OrganReconstruction& o = out.organs[static_cast<std::size_t>(i)];
    const auto t0 = Clock::now();
    measure_start(o, template_faces, options.seed);
    choose_schedule(o, options);
    o.seconds_start = seconds_since(t0);
  });

  // 2. The fields that keep neighbours apart: each organ's shape-based interpolation of its mask
  //    (the signed distance whose zero set is its initial surface).
  std::vector<std::shared_ptr<optim::ExclusionFields>> exclusion(static_cast<std::size_t>(n));
  const bool refining = options.refine.iterations > 0;
  if (options.separate_organs && refining && n > 1) {
    std::vector<geo::ScalarField> field(static_cast<std::size_t>(n));
    std::vector<geo::BoundingBox> box(static_cast<std::size_t>(n));
    for_each_organ(n, [&](int i) {
      const InitialSurface& s = out.organs[static_cast<std::size_t>(i)].input.initial;
      geo::SliceInterpolationOptions si;
      si.factor = model.input_options().surface.interpolation_factor;
      si.max_voxels = options.max_voxels;
      field[static_cast<std::size_t>(i)] = geo::interpolate_slices(s.mask, si);
      box[static_cast<std::size_t>(i)] = mask_box(s.mask, 0.5 * options.neighbour_distance_mm);
    });
    for (int i = 0; i < n; ++i) {
      auto f = std::make_shared<optim::ExclusionFields>();
      f->margin_mm = options.contact_margin_mm;
      for (int j = 0; j < n; ++j)
        if (j != i && overlap(box[static_cast<std::size_t>(i)], box[static_cast<std::size_t>(j)]))
          f->neighbours.push_back(field[static_cast<std::size_t>(j)]);
      if (f->neighbours.empty()) continue;
      f->own = field[static_cast<std::size_t>(i)];
      exclusion[static_cast<std::size_t>(i)] = std::move(f);
    }
  }

  // 3. Refinement from the hot start (or the network's output alone), again with the extended
  //    budget when the short one ends below min_native_dsc or folded; then each organ's checks.
  for_each_organ(n, [&](int i) {
    OrganReconstruction& o = out.organs[static_cast<std::size_t>(i)];
    auto t0 = Clock::now();
    const auto refine = [&] {
      FitOptions fit = options.refine;
      if (o.schedule == RefineSchedule::extended) {
        fit.iterations = options.extended_iterations;
        fit.coarse_from_start = options.extended_coarse_levels > 0;
        fit.coarse_levels = options.extended_coarse_levels;
        // The cold fit's retry, as `fit` has it; with the cold fallback, the fallback is the retry.
        fit.min_native_dsc = options.cold_fallback ? 0.0 : options.min_native_dsc;
      }
      fit.seed = options.seed;
      fit.template_level = model.template_level;
      fit.exclusion = exclusion[static_cast<std::size_t>(i)];
      if (!refining) fit.untangle = false;  // the network's output as it is
      o.fit = fit_template(o.input.initial.mesh, fit, &o.input.initial.mask, &o.start);
    };
    refine();
    if (o.schedule == RefineSchedule::hot) o.hot_folded_pairs = o.fit.self_intersections_fitted;
    if (o.schedule == RefineSchedule::hot && o.can_extend) {
      if (options.min_native_dsc > 0) {
        o.hot_native_dsc = o.fit.final_terms.dsc;  // fit_template measured it against this mask
        if (o.hot_native_dsc < options.min_native_dsc) o.extended_by = ExtendedBy::native_dsc;
      }
      if (o.extended_by == ExtendedBy::none && options.extend_folded && o.hot_folded_pairs > 0)
        o.extended_by = ExtendedBy::folded;
      if (o.extended_by != ExtendedBy::none) {
        const int hot_iterations = o.fit.iterations_run;
        o.schedule = RefineSchedule::extended;
        refine();
        o.fit.iterations_run += hot_iterations;
      }
    }
    if (o.schedule == RefineSchedule::extended && options.cold_fallback && options.min_native_dsc > 0 &&
        o.fit.final_terms.dsc < options.min_native_dsc) {
      // The cold fit: the refinement's objective, data and log, but its own start and coarse
      // levels, the extended budget and the retry below min_native_dsc.
      FitOptions cold = options.refine;
      cold.iterations = options.extended_iterations;
      cold.coarse_from_start = false;
      cold.coarse_levels = options.extended_coarse_levels;
      cold.min_native_dsc = options.min_native_dsc;
      cold.seed = options.seed;
      cold.template_level = model.template_level;
      cold.exclusion = exclusion[static_cast<std::size_t>(i)];
      FitResult c = fit_template(o.input.initial.mesh, cold, &o.input.initial.mask);
      o.cold_fallback.ran = true;
      o.cold_fallback.extended_native_dsc = o.fit.final_terms.dsc;
      o.cold_fallback.cold_native_dsc = c.final_terms.dsc;
      o.cold_fallback.kept = c.final_terms.dsc > o.fit.final_terms.dsc && c.self_intersections <= o.fit.self_intersections;
      if (o.cold_fallback.kept) {
        c.iterations_run += o.fit.iterations_run;
        o.fit = std::move(c);
        o.schedule = RefineSchedule::cold;
      } else {
        o.fit.iterations_run += c.iterations_run;
      }
    }
    o.seconds_refine = seconds_since(t0);
  });

  // 4. Contacts between organs whose surfaces' boxes overlap; crossings repaired locally.
  auto t0 = Clock::now();
  if (n > 1) {
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b) {
        geo::Mesh& ma = out.organs[static_cast<std::size_t>(a)].fit.mesh;
        geo::Mesh& mb = out.organs[static_cast<std::size_t>(b)].fit.mesh;
        const geo::SurfaceContact c = geo::surface_contact(ma, mb);
        if (!c.touching()) continue;
        OrganContact contact{a, b, static_cast<int>(c.crossing.size()), static_cast<int>(c.crossing.size())};
        contact.contained = c.a_inside_b || c.b_inside_a;
        if (!c.crossing.empty() && options.separate_organs && refining) {
          const geo::SeparationResult r = geo::separate_surfaces(ma, mb);
          contact.crossing_pairs = r.crossing_after;
          contact.vertices_moved = r.moved_vertices;
          contact.max_repair_mm = r.max_move_mm;
        }
        out.contacts.push_back(contact);
      }
    for (auto& o : out.organs) o.fit.canonical.V = o.fit.frame.to_canonical(o.fit.mesh.V);
  }
  out.seconds_contacts = seconds_since(t0);
  for_each_organ(n, [&](int i) {
    OrganReconstruction& o = out.organs[static_cast<std::size_t>(i)];
    const auto t1 = Clock::now();
    o.report = geo::check_mesh(o.fit.mesh);
    o.seconds_checks += seconds_since(t1);
  });
  return out;
}

}  // namespace pm::recon
