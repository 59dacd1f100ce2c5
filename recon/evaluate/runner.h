// The per-case runner of `pelvimesh evaluate`: every organ of every scan (at every slice
// placement) reconstructed by every selected method and measured, rows cached on disk
// (cache.h) so that a rerun computes only what is missing or stale.
//
// Parallel over scans x placements with pm::parallel_for (each isolated: a thread waiting inside
// one scan's nested loops never starts another scan on its stack); within a scan, organs and
// methods run in order. Every row is computed from its own inputs and seeds only, so the rows do
// not depend on the thread count or on which rows came from the cache; only the times differ.
// A method that fails on an organ (InputError) gives a row with `error` set (cached too); other
// exceptions give a row with error "internal: ..." that is not cached. Nothing stops the others.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "recon/evaluate/case_list.h"
#include "recon/evaluate/methods.h"
#include "recon/evaluate/result.h"

namespace pm::eval {

struct EvaluateOptions {
  std::vector<MethodSpec> methods;
  MethodOptions method;     // fit options, curves, measure options
  // Slice placements (recon/phantom/placement.h): 0 is the scan's own label map; k > 0 re-rasterises
  // the scan's true surfaces with phantom::placement(k, placements, max_tilt_deg, seed) (slice
  // phase k / placements, a random tilt), which needs every organ's true surface.
  int placements = 1;
  double max_tilt_deg = 10.0;
  std::uint64_t seed = 0;
  TetSettings tet_settings = TetSettings::paper;
  // Tetrahedral meshes (Table 3) of the methods named in tet_methods, on the first tet_scans
  // scans at placement 0 (-1: every scan; 0: none). Gmsh runs one mesh at a time in a process
  // and the smoothed marching-cubes surfaces give 10^5-10^6 tets, hence the subset.
  int tet_scans = 3;
  std::vector<std::string> tet_methods = {"laplacian", "taubin", "hc", "wsinc", "cold", "network", "hybrid"};
  std::string cache_dir;    // "" : no cache
};

struct Progress {
  int done = 0, total = 0;  // rows
  int cached = 0, failed = 0;
  std::string last;         // "P001 bladder cold"
};
using ProgressFn = std::function<void(const Progress&)>;

struct Evaluation {
  std::vector<OrganResult> rows;  // scan order, placement, organ order, method order
  int computed = 0, cached = 0, failed = 0;
  double seconds = 0;             // wall time of the run
};

// The key of one row (cache.h): everything it depends on. `inputs` is the scan's file fingerprint
// (label map and true surfaces).
std::string row_key(const OrganResult& row, const OrganCase& organ, const MethodSpec& method, const Models& models,
                    const EvaluateOptions& options, const std::string& inputs, bool with_tets);

Evaluation run_evaluation(const CaseList& cases, Models& models, const EvaluateOptions& options,
                          const ProgressFn& progress = {});

}  // namespace pm::eval
