// tables.md of `pelvimesh evaluate`: the paper's Table 1 (methods x metrics, per organ, fidelity
// and quality), Table 2 (GeoConv vs 1DConv, stage-1 models), Table 3 (tetrahedral quality vs
// the smoothers, pooled over organs), the Fig. 5 table (full / semi / two-stage amortisation,
// normalised scores) and the Fig. 6 table (DSC and distance vs iteration, hot vs cold start).
// Each cell: mean (95% CI) with the paper's significance stars, a P column of two-tailed paired
// t-tests against the table's reference method; the paper's own numbers in rows marked "paper:".
// A table whose methods were not run says so in one line instead of being left out silently.
#pragma once

#include <map>

#include <string>
#include <vector>

#include "recon/evaluate/aggregate.h"
#include "recon/evaluate/measure.h"

namespace pm::eval {

struct TablesContext {
  std::string reference;    // the method the p-values of Tables 1 and 3 compare against
  std::string description;  // one paragraph at the top: data, command, machine, time
  TetSettings tet_settings = TetSettings::paper;
  // The methods whose overall score (eq. 14-15) Table 1 gives: those that deform the template
  // (same vertex count, LS against the same sphere). ELC and LS depend on the mesh resolution
  // and on what "before" is, so a score that mixes a 10^5-vertex smoothed surface with a
  // 2562-vertex template would reward resolution, not quality. Empty: every method with all five.
  std::vector<std::string> score_methods;
};

// The method the tables compare against: "hybrid" when run, else "hot", else "cold", else the first.
std::string default_reference(const Aggregates& a);

std::string tables_markdown(const Aggregates& a, const TablesContext& context);

// Issue 16's Fig. 6 figure on two mean distance curves (iteration -> mm, ascending iterations):
// the first iteration at which `hot` is within 2 % of its last value, and the first at which
// `cold` reaches that distance (-1: it never does). Empty curves: both -1.
struct ConvergenceRatio {
  double target_mm = 0;  // 1.02 x hot's last value
  int hot_iteration = -1, cold_iteration = -1;
  bool cold_reaches() const { return cold_iteration >= 0; }
  // hot / cold iterations: 0 when cold never reaches it; at iteration 0, 1 if hot is there too, else +inf.
  double ratio() const;
};
ConvergenceRatio convergence_ratio(const std::map<int, double>& hot, const std::map<int, double>& cold);

// "0.0055** (0.0048–0.0062)": 4 significant digits; stars from `test` when given.
std::string mean_ci_cell(const stats::Summary& s, const stats::PairedTest* test);
// 4 significant digits, or "—" for NaN.
std::string format_value(double v);

}  // namespace pm::eval
