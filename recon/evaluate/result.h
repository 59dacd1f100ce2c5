// One row of the evaluation: one organ of one scan (at one slice placement) reconstructed by one
// method, with every measure of METHOD.md §5 (NaN where a measure does not apply or could not be
// computed), the tetrahedral quality when meshed, and the convergence curve of the fit methods.
//
// Canonical units are those of the reference frame: the true surface's canonical frame
// (geo::CanonicalFrame::of its vertices) when the truth is known, else the frame of the organ's
// marching-cubes surface.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace pm::eval {

enum class Metric {
  cd,                       // eq. 8, 5000 samples per surface, canonical units^2, vs the truth
  cd_mm2,                   // the same in mm^2
  dsc64,                    // eq. 9 on the 64^3 grid, vs the truth
  nc,                       // eq. 10
  ls,                       // eq. 11-12 (mean), vs the template or the smoother's input; canonical
  elc,                      // eq. 13 (mean over directed edges), canonical units^2
  mean_distance,            // mean symmetric point-to-surface distance to the truth, mm
  hd95,                     // mm
  native_dsc,               // re-voxelised on the mask's grid against the (cleaned) mask
  self_intersecting_faces,  // percent of faces
  fe_ready,                 // 1 closed, manifold, genus 0, outward, no self-intersection; else 0
  vertices,
  seconds,                  // the method's own time (the initial surface included)
  iterations,               // of the fit or refinement that made the surface (NaN: no fit); the hybrid's
                            // 100, or the cold fit's iterations for a far start (extended schedule)
  tets,                     // tetrahedral mesh (Table 3), same Gmsh settings for every method
  tets_inverted,
  sicn_min, sicn_worst10,
  sige_min, sige_worst10,
  gamma_min, gamma_worst10,
  tet_seconds,
};
inline constexpr int kMetricCount = static_cast<int>(Metric::tet_seconds) + 1;

enum class Better { lower, higher, none };

struct MetricInfo {
  Metric metric;
  const char* key;    // column name in cases.csv / summary.json
  const char* label;  // heading in tables.md
  Better better;
};
// Every metric in enum order.
const std::array<MetricInfo, kMetricCount>& metric_infos();
const MetricInfo& info(Metric m);

// DSC and mean distance to the truth at one logged iteration (Fig. 6).
struct CurvePoint {
  int iteration = 0;
  double dsc64 = NAN;
  double mean_distance = NAN;
};

struct OrganResult {
  std::string scan;     // Scan::id
  int placement = 0;    // 0: the label map as given; k > 0: the truth re-rasterised (runner.h)
  std::string organ;
  std::string method;
  std::string error;      // why the method failed (empty: it ran); the metrics are then NaN
  std::string tet_error;  // why the tetrahedral meshing failed (empty: it ran or was not asked)
  std::array<double, kMetricCount> values;
  std::vector<CurvePoint> curve;  // cold fit and hot-start refinement only

  OrganResult() { values.fill(NAN); }
  double& operator[](Metric m) { return values[static_cast<std::size_t>(m)]; }
  double operator[](Metric m) const { return values[static_cast<std::size_t>(m)]; }
  bool ok() const { return error.empty(); }
};

// The cache's text form: one "key value" line per field, doubles with 17 significant digits
// (read back bit for bit), NaN as "nan"; strings escaped (\n, \\). parse_result throws
// InputError naming `source` on a malformed text.
std::string serialize(const OrganResult& r);
OrganResult parse_result(const std::string& text, const std::string& source);

}  // namespace pm::eval
