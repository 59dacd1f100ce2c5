#include "recon/evaluate/runner.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>

#include "common/error.h"
#include "common/hash.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "recon/evaluate/cache.h"
#include "recon/phantom/placement.h"

namespace pm::eval {

namespace {

using Clock = std::chrono::steady_clock;

struct Unit {
  int scan = 0, placement = 0;
};

bool wants_tets(const EvaluateOptions& o, const MethodSpec& m, int scan_index, int placement) {
  if (placement != 0 || o.tet_scans == 0) return false;
  if (o.tet_scans > 0 && scan_index >= o.tet_scans) return false;
  return std::find(o.tet_methods.begin(), o.tet_methods.end(), m.name) != o.tet_methods.end();
}

bool has_curve(const MethodSpec& m) { return m.kind == MethodKind::cold_fit || m.kind == MethodKind::refined; }

std::string scan_inputs(const Scan& scan) {
  Hash64 h;
  h.add(file_fingerprint(scan.mask_path));
  for (const OrganCase& o : scan.organs) h.add(file_fingerprint(o.truth_path));
  return h.hex();
}

}  // namespace

std::string row_key(const OrganResult& row, const OrganCase& organ, const MethodSpec& method, const Models& models,
                    const EvaluateOptions& o, const std::string& inputs, bool with_tets) {
  Hash64 h;
  h.add("pelvimesh evaluate row v1");
  h.add(code_fingerprint());
  h.add(inputs);
  h.add(row.scan);
  h.add(row.placement);
  if (row.placement > 0) {
    h.add(static_cast<std::uint64_t>(o.seed));
    h.add(o.placements);  // placement k of K: its slice phase is k / K
    h.add(o.max_tilt_deg);
  }
  h.add(organ.organ);
  h.add(organ.label);
  h.add(method.name);
  h.add(static_cast<int>(method.kind));
  h.add(static_cast<int>(method.smoother));
  if (method.needs_model()) h.add(models.checksum(method.model));
  const MeasureOptions& m = o.method.measure;
  h.add(m.cd_samples);
  h.add(m.distance_samples);
  h.add(m.dsc_grid);
  h.add(static_cast<std::uint64_t>(m.seed));
  const recon::FitOptions& f = o.method.fit;
  if (method.kind == MethodKind::cold_fit || method.kind == MethodKind::refined) {
    h.add(f.iterations);
    h.add(f.template_level);
    h.add(f.coarse_levels);
    h.add(f.learning_rate);
  }
  if (method.kind == MethodKind::hybrid) h.add(o.method.hybrid_iterations);
  if (method.kind == MethodKind::cold_fit || method.kind == MethodKind::refined || method.kind == MethodKind::hybrid) {
    h.add(f.target_points);
    h.add(static_cast<std::uint64_t>(f.seed));
  }
  if (has_curve(method)) {
    h.add(o.method.curve_every);
    h.add(m.curve_samples);
  }
  h.add(with_tets ? 1 : 0);
  if (with_tets) h.add(tet_settings_name(o.tet_settings));
  return h.hex();
}

Evaluation run_evaluation(const CaseList& cases, Models& models, const EvaluateOptions& options,
                          const ProgressFn& progress) {
  if (options.placements < 1) throw InputError("evaluate: --placements must be >= 1");
  if (options.methods.empty()) throw InputError("evaluate: no method selected");
  for (const MethodSpec& m : options.methods)
    if (m.needs_model()) models.get(m.model);  // InternalError here rather than in a worker
  const auto t0 = Clock::now();
  const int n_methods = static_cast<int>(options.methods.size());

  // Row slots in output order; a unit (scan, placement) owns a contiguous block.
  std::vector<Unit> units;
  std::vector<std::size_t> first_row;
  std::size_t rows = 0;
  for (int s = 0; s < static_cast<int>(cases.scans.size()); ++s)
    for (int p = 0; p < options.placements; ++p) {
      units.push_back({s, p});
      first_row.push_back(rows);
      rows += cases.scans[static_cast<std::size_t>(s)].organs.size() * static_cast<std::size_t>(n_methods);
    }
  Evaluation result;
  result.rows.resize(rows);
  const ResultCache cache(options.cache_dir);

  std::mutex progress_mutex;
  Progress state;
  state.total = static_cast<int>(rows);
  auto report = [&](const OrganResult& row, bool cached) {
    std::lock_guard<std::mutex> lock(progress_mutex);
    state.done += 1;
    state.cached += cached ? 1 : 0;
    state.failed += row.ok() ? 0 : 1;
    state.last = row.scan + (row.placement ? " p" + std::to_string(row.placement) : "") + " " + row.organ + " " + row.method;
    if (progress) progress(state);
  };

  parallel_for(static_cast<std::ptrdiff_t>(units.size()), 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t u = begin; u < end; ++u) {
      isolate([&] {
        const Unit unit = units[static_cast<std::size_t>(u)];
        const Scan& scan = cases.scans[static_cast<std::size_t>(unit.scan)];
        std::size_t slot = first_row[static_cast<std::size_t>(u)];
        // Keys first: a scan whose rows are all cached is not even read.
        std::string inputs_error;
        std::string inputs;
        try {
          inputs = scan_inputs(scan);
        } catch (const InputError& e) {
          inputs_error = e.what();
        }
        std::vector<OrganResult> todo;
        std::vector<std::string> keys;
        std::vector<std::size_t> slots;
        for (const OrganCase& organ : scan.organs)
          for (const MethodSpec& method : options.methods) {
            OrganResult row;
            row.scan = scan.id;
            row.placement = unit.placement;
            row.organ = organ.organ;
            row.method = method.name;
            if (!inputs_error.empty()) {
              row.error = inputs_error;
              result.rows[slot++] = row;
              report(row, false);
              continue;
            }
            const std::string key =
                row_key(row, organ, method, models, options, inputs, wants_tets(options, method, unit.scan, unit.placement));
            if (std::optional<OrganResult> hit = cache.load(row, key)) {
              result.rows[slot++] = *hit;
              report(*hit, true);
              continue;
            }
            todo.push_back(row);
            keys.push_back(key);
            slots.push_back(slot++);
          }
        if (todo.empty()) return;

        // The scan's label map (as given, or re-rasterised for placement > 0) and true surfaces.
        std::string scan_error;
        geo::LabelMap labels;
        std::vector<geo::Mesh> truths(scan.organs.size());
        try {
          for (std::size_t o = 0; o < scan.organs.size(); ++o)
            if (!scan.organs[o].truth_path.empty()) truths[o] = geo::read_mesh(scan.organs[o].truth_path);
          if (unit.placement == 0) {
            labels = geo::read_label_map(scan.mask_path);
          } else {
            std::vector<const geo::Mesh*> meshes;
            std::vector<int> ids;
            for (std::size_t o = 0; o < scan.organs.size(); ++o) {
              if (scan.organs[o].truth_path.empty())
                throw InputError(scan.mask_path + ": placement " + std::to_string(unit.placement) + " needs the true surface of " +
                                 scan.organs[o].organ);
              meshes.push_back(&truths[o]);
              ids.push_back(scan.organs[o].label);
            }
            phantom::PlacedAnatomy placed = phantom::place(
                meshes, ids, phantom::placement(unit.placement, options.placements, options.max_tilt_deg, options.seed));
            labels = std::move(placed.labels);
            for (std::size_t o = 0; o < truths.size(); ++o) truths[o] = std::move(placed.truth[o]);  // tilted with the anatomy
          }
        } catch (const InputError& e) {
          scan_error = e.what();
        }

        std::vector<std::unique_ptr<OrganData>> data;
        std::vector<OrganData*> data_ptrs;
        for (std::size_t o = 0; o < scan.organs.size(); ++o) {
          const OrganCase& organ = scan.organs[o];
          const geo::Mesh* truth = organ.truth_path.empty() || !scan_error.empty() ? nullptr : &truths[o];
          data.push_back(std::make_unique<OrganData>(labels, organ.label, scan.mask_path, truth));
          data_ptrs.push_back(data.back().get());
        }
        std::map<std::string, HybridRuns> hybrid;  // by method name, made on first use
        std::size_t next = 0;
        for (std::size_t o = 0; o < scan.organs.size() && next < todo.size(); ++o) {
          const OrganCase& organ = scan.organs[o];
          OrganData& organ_data = *data[o];
          for (const MethodSpec& method : options.methods) {
            if (next >= todo.size() || todo[next].organ != organ.organ || todo[next].method != method.name) continue;
            OrganResult& row = todo[next];
            bool cacheable = true;
            auto fail = [&](const std::string& error) {
              row = OrganResult{};
              row.scan = scan.id;
              row.placement = unit.placement;
              row.organ = organ.organ;
              row.method = method.name;
              row.error = error;
            };
            if (!scan_error.empty()) {
              row.error = scan_error;
            } else {
              try {
                MethodRun run;
                if (method.kind == MethodKind::hybrid) {
                  auto h = hybrid.find(method.name);
                  if (h == hybrid.end())
                    h = hybrid.emplace(method.name, run_hybrid(method, labels, scan.organs, data_ptrs, scan.mask_path, models,
                                                               options.method)).first;
                  if (!h->second.runs[o]) throw InputError(h->second.errors[o]);
                  run = std::move(*h->second.runs[o]);
                } else {
                  run = run_method(method, organ_data, organ.organ, models, options.method);
                }
                row[Metric::seconds] = run.seconds + organ_data.setup_seconds(method, models);
                row[Metric::iterations] = run.iterations >= 0 ? run.iterations : NAN;
                measure_surface(run.mesh, organ_data.reference(), run.ls_before ? &*run.ls_before : nullptr,
                                options.method.measure, row);
                row.curve = std::move(run.curve);
                if (wants_tets(options, method, unit.scan, unit.placement)) measure_tets(run.mesh, options.tet_settings, row);
              } catch (const InputError& e) {
                fail(e.what());
              } catch (const std::exception& e) {
                fail(std::string("internal: ") + e.what());
                cacheable = false;
              }
            }
            if (cacheable) cache.store(row, keys[next]);
            result.rows[slots[next]] = row;
            report(row, false);
            ++next;
          }
        }
      });
    }
  });
  for (const OrganResult& r : result.rows) {
    if (!r.ok()) ++result.failed;
  }
  result.cached = state.cached;
  result.computed = state.done - state.cached;
  result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

}  // namespace pm::eval
