#include "recon/evaluate/tables.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "geometry/metrics.h"
#include "recon/evaluate/paper_numbers.h"

namespace pm::eval {

namespace {

const char* kDash = "—";

std::string join_row(const std::vector<std::string>& cells) {
  std::string s = "|";
  for (const std::string& c : cells) s += " " + c + " |";
  return s + "\n";
}

std::string header(const std::vector<std::string>& cells) {
  std::string s = join_row(cells) + "|";
  for (std::size_t i = 0; i < cells.size(); ++i) s += "---|";
  return s + "\n";
}

// The (value, P) cells of one metric for one method against `reference`.
std::vector<std::string> metric_cells(const Aggregates& a, const std::string& organ, const std::string& method,
                                      const std::string& reference, Metric metric, bool with_p) {
  const std::optional<stats::Summary> s = a.summary(organ, method, metric);
  if (!s) return with_p ? std::vector<std::string>{kDash, kDash} : std::vector<std::string>{kDash};
  const std::optional<stats::PairedTest> t = a.paired(organ, method, reference, metric);
  std::vector<std::string> out{mean_ci_cell(*s, t ? &*t : nullptr)};
  if (with_p) out.push_back(method == reference ? "--" : t ? stats::format_p(t->p) : "n/a");
  return out;
}

std::string mean_cell(const Aggregates& a, const std::string& organ, const std::string& method, Metric metric) {
  const std::optional<stats::Summary> s = a.summary(organ, method, metric);
  return s ? format_value(s->mean) : kDash;
}

std::string count_cell(const Aggregates& a, const std::string& organ, const std::string& method) {
  const int n = a.cases(organ, method), failed = a.failures(organ, method);
  return failed ? std::to_string(n - failed) + " (" + std::to_string(failed) + " failed)" : std::to_string(n);
}

// Eq. 14-15 on the method means of one organ, over the methods that have all five metrics.
std::map<std::string, geo::NormalizedScores> overall_scores(const Aggregates& a, const std::string& organ,
                                                           const std::vector<std::string>& methods) {
  std::vector<std::string> names;
  std::vector<geo::MetricRow> rows;
  for (const std::string& m : methods) {
    const auto cd = a.summary(organ, m, Metric::cd), dsc = a.summary(organ, m, Metric::dsc64),
               nc = a.summary(organ, m, Metric::nc), elc = a.summary(organ, m, Metric::elc),
               ls = a.summary(organ, m, Metric::ls);
    if (!cd || !dsc || !nc || !elc || !ls) continue;
    names.push_back(m);
    rows.push_back({.cd = cd->mean, .dsc = dsc->mean, .nc = nc->mean, .elc = elc->mean, .ls = ls->mean});
  }
  std::map<std::string, geo::NormalizedScores> out;
  const std::vector<geo::NormalizedScores> scores = geo::normalized_scores(rows);
  for (std::size_t i = 0; i < names.size(); ++i) out[names[i]] = scores[i];
  return out;
}

std::string percent_cell(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

void table1(std::ostringstream& out, const Aggregates& a, const TablesContext& c) {
  out << "## Table 1: reconstruction methods (per organ)\n\n"
      << "Fidelity against the true surfaces (CD: eq. 8, 5000 samples per surface, canonical units of the truth's frame; "
         "DSC: eq. 9 on 64^3); mean (95% CI), paired t-test against **"
      << c.reference << "**. Quality (NC eq. 10, ELC eq. 13 in canonical units, LS eq. 11-12 against the template or the "
         "smoother's input), self-intersecting faces, FE-ready fraction, the weighted overall score (eq. 14-15 on the means; "
         "among the template methods only, since ELC and LS depend on the mesh resolution) and the time per organ.\n\n";
  for (const std::string& organ : a.organs()) {
    out << "### " << organ << ": fidelity\n\n";
    out << header({"method", "n", "CD", "P", "CD (mm^2)", "DSC", "P", "mean dist (mm)", "P", "HD95 (mm)", "native DSC", "P"});
    for (const std::string& m : a.methods()) {
      std::vector<std::string> row{m, count_cell(a, organ, m)};
      for (auto [metric, with_p] : std::vector<std::pair<Metric, bool>>{{Metric::cd, true}, {Metric::cd_mm2, false},
                                                                         {Metric::dsc64, true}, {Metric::mean_distance, true},
                                                                         {Metric::hd95, false}, {Metric::native_dsc, true}}) {
        const std::vector<std::string> cells = metric_cells(a, organ, m, c.reference, metric, with_p);
        row.insert(row.end(), cells.begin(), cells.end());
      }
      out << join_row(row);
    }
    for (const paper::Table1Row& p : paper::table1_ours())
      if (organ == p.organ)
        out << join_row({"paper: Ours (its network, vs its optimised reference)", "20", p.cd.value, p.cd.p, "", p.dsc.value,
                         p.dsc.p, "", "", "", "", ""});
    out << "\n### " << organ << ": quality\n\n";
    out << header({"method", "NC", "P", "ELC", "P", "LS", "P", "self-int. faces (%)", "FE-ready (%)", "overall score",
                   "time (s)"});
    const std::map<std::string, geo::NormalizedScores> scores =
        overall_scores(a, organ, c.score_methods.empty() ? a.methods() : c.score_methods);
    for (const std::string& m : a.methods()) {
      std::vector<std::string> row{m};
      for (Metric metric : {Metric::nc, Metric::elc, Metric::ls}) {
        const std::vector<std::string> cells = metric_cells(a, organ, m, c.reference, metric, true);
        row.insert(row.end(), cells.begin(), cells.end());
      }
      row.push_back(mean_cell(a, organ, m, Metric::self_intersecting_faces));
      const auto fe = a.summary(organ, m, Metric::fe_ready);
      row.push_back(fe ? percent_cell(100 * fe->mean) : kDash);
      const auto s = scores.find(m);
      row.push_back(s == scores.end() ? kDash : percent_cell(s->second.overall));
      row.push_back(mean_cell(a, organ, m, Metric::seconds));
      out << join_row(row);
    }
    out << "\n";
  }
}

void table2(std::ostringstream& out, const Aggregates& a) {
  out << "## Table 2: GeoConv vs 1DConv (stage-1 models, network alone)\n\n";
  if (!a.has_method("1dconv") || !a.has_method("full")) {
    out << "Not run: needs the ablation models `--ablation 1dconv=MODEL` (1DConv, stage 1 only) and `--ablation "
           "full=MODEL` (GeoConv, stage 1 only).\n\n";
    return;
  }
  for (const std::string& organ : a.organs()) {
    out << "### " << organ << " (P: 1dconv vs full)\n\n";
    out << header({"method", "n", "CD", "P", "DSC", "P", "ELC", "P", "NC", "P", "LS", "P"});
    for (const std::string& m : {std::string("1dconv"), std::string("full")}) {
      std::vector<std::string> row{m == "full" ? "full (GeoConv)" : "1dconv", count_cell(a, organ, m)};
      for (Metric metric : {Metric::cd, Metric::dsc64, Metric::elc, Metric::nc, Metric::ls}) {
        const std::vector<std::string> cells = metric_cells(a, organ, m, "full", metric, true);
        row.insert(row.end(), cells.begin(), cells.end());
      }
      out << join_row(row);
    }
    for (const paper::Table2Row& p : paper::table2())
      if (organ == p.organ)
        out << join_row({std::string("paper: ") + p.method, "20", p.cd.value, p.cd.p, p.dsc.value, p.dsc.p, p.elc.value,
                         p.elc.p, p.nc.value, p.nc.p, p.ls.value, p.ls.p});
    out << "\n";
  }
}

void table3(std::ostringstream& out, const Aggregates& a, const TablesContext& c) {
  std::vector<std::string> methods;
  for (const std::string& m : a.methods())
    if (a.summary(kAllOrgans, m, Metric::tets) || a.tet_failures(kAllOrgans, m) > 0) methods.push_back(m);
  out << "## Table 3: tetrahedral quality (pooled over organs)\n\n";
  if (methods.empty()) {
    out << "Not run: no method was tetrahedralised (`--tet-scans 0`, or no tet method selected).\n\n";
    return;
  }
  const std::string reference =
      std::find(methods.begin(), methods.end(), c.reference) != methods.end() ? c.reference : methods.back();
  out << "Gmsh 4.8 Delaunay, the same settings for every surface (" << tet_settings_name(c.tet_settings)
      << (c.tet_settings == TetSettings::paper ? ": the surface as given, Gmsh's own optimiser, as the paper"
                                               : ": pelvimesh tetra's remeshing and tet improvement")
      << "); paired t-test against **" << reference << "**.\n\n";
  for (const auto& [label, min_metrics, key] :
       std::vector<std::tuple<std::string, std::array<Metric, 3>, std::string>>{
           {"Lowest element-wise value", {Metric::sicn_min, Metric::sige_min, Metric::gamma_min}, "lowest"},
           {"Mean of 10 worst elements", {Metric::sicn_worst10, Metric::sige_worst10, Metric::gamma_worst10}, "worst10"}}) {
    out << "### " << label << "\n\n";
    out << header({"method", "meshed", "minSICN", "P", "minSIGE", "P", "Gamma", "P", "tets", "inverted", "tet time (s)"});
    for (const std::string& m : methods) {
      const auto n = a.summary(kAllOrgans, m, Metric::tets);
      const int failed = a.tet_failures(kAllOrgans, m);
      std::vector<std::string> row{m, std::to_string(n ? n->n : 0) + (failed ? " (" + std::to_string(failed) + " failed)" : "")};
      for (Metric metric : min_metrics) {
        const std::vector<std::string> cells = metric_cells(a, kAllOrgans, m, reference, metric, true);
        row.insert(row.end(), cells.begin(), cells.end());
      }
      row.push_back(mean_cell(a, kAllOrgans, m, Metric::tets));
      row.push_back(mean_cell(a, kAllOrgans, m, Metric::tets_inverted));
      row.push_back(mean_cell(a, kAllOrgans, m, Metric::tet_seconds));
      out << join_row(row);
    }
    for (const paper::Table3Row& p : paper::table3())
      if (key == p.statistic)
        out << join_row({std::string("paper: ") + p.method, "", p.sicn.value, p.sicn.p, p.sige.value, p.sige.p, p.gamma.value,
                         p.gamma.p, "", "", ""});
    out << "\n";
  }
}

void fig5(std::ostringstream& out, const Aggregates& a) {
  out << "## Fig. 5: training strategies (network alone)\n\n";
  std::vector<std::string> methods;
  for (const char* m : {"full", "semi", "network"})
    if (a.has_method(m)) methods.push_back(m);
  if (methods.size() < 2 || !a.has_method("network")) {
    out << "Not run: needs the main (two-stage) model and at least one of `--ablation full=MODEL` (stage 1 only) and "
           "`--ablation semi=MODEL` (stage 2 only).\n\n";
    return;
  }
  out << "Normalised scores (eq. 14, % of the best mean among these rows) and the overall score (eq. 15); then the means "
         "(95% CI) with paired t-tests against the two-stage model (`network`). The paper gives this as a bar chart only.\n\n";
  for (const std::string& organ : a.organs()) {
    out << "### " << organ << "\n\n";
    out << header({"method", "S_CD", "S_DSC", "S_NC", "S_ELC", "S_LS", "overall", "CD", "P", "DSC", "P", "NC", "P", "ELC", "P",
                   "LS", "P"});
    const std::map<std::string, geo::NormalizedScores> scores = overall_scores(a, organ, methods);
    for (const std::string& m : methods) {
      std::vector<std::string> row{m == "network" ? "two-stage (network)" : m};
      const auto s = scores.find(m);
      if (s == scores.end()) {
        for (int k = 0; k < 6; ++k) row.push_back(kDash);
      } else {
        for (double v : {s->second.cd, s->second.dsc, s->second.nc, s->second.elc, s->second.ls, s->second.overall})
          row.push_back(percent_cell(v));
      }
      for (Metric metric : {Metric::cd, Metric::dsc64, Metric::nc, Metric::elc, Metric::ls}) {
        const std::vector<std::string> cells = metric_cells(a, organ, m, "network", metric, true);
        row.insert(row.end(), cells.begin(), cells.end());
      }
      out << join_row(row);
    }
    out << "\n";
  }
}

void fig6(std::ostringstream& out, const Aggregates& a) {
  out << "## Fig. 6: convergence from the cold and the hot start\n\n";
  if (!a.has_method("cold")) {
    out << "Not run: needs the `cold` method (and `hot`, with a model, for the hot start).\n\n";
    return;
  }
  out << "DSC (64^3) and mean distance to the truth (mm) of the surface during the fit: mean (95% CI) over the cases; "
         "`cold` starts from the template (the fit's default start), `hot` from the network's prediction. Figures: "
         "fig6_dsc.svg, fig6_distance.svg.\n\n";
  for (const std::string& organ : a.organs()) {
    const auto cold_dsc = a.curve(organ, "cold", true);
    if (cold_dsc.empty()) continue;
    const auto cold_dist = a.curve(organ, "cold", false), hot_dsc = a.curve(organ, "hot", true),
               hot_dist = a.curve(organ, "hot", false);
    out << "### " << organ << "\n\n";
    out << header({"iteration", "cold DSC", "hot DSC", "cold dist (mm)", "hot dist (mm)"});
    const int last = cold_dsc.rbegin()->first;
    std::vector<int> checkpoints;
    for (int it : {0, 10, 50, 100, 200, 500, 1000})
      if (it <= last) checkpoints.push_back(it);
    if (checkpoints.back() != last) checkpoints.push_back(last);
    auto cell = [](const std::map<int, std::vector<double>>& curve, int it) -> std::string {
      // The logged iteration nearest to `it` at or below it.
      auto found = curve.upper_bound(it);
      if (found == curve.begin()) return kDash;
      --found;
      if (found->second.empty()) return kDash;
      const stats::Summary s = stats::summarize(found->second);
      std::string text = mean_ci_cell(s, nullptr);
      if (found->first != it) text += " @" + std::to_string(found->first);
      return text;
    };
    for (int it : checkpoints)
      out << join_row({std::to_string(it), cell(cold_dsc, it), cell(hot_dsc, it), cell(cold_dist, it), cell(hot_dist, it)});
    out << "\n";
    const auto mean_curve = [](const std::map<int, std::vector<double>>& curve) {
      std::map<int, double> m;
      for (const auto& [it, v] : curve)
        if (!v.empty()) m[it] = stats::summarize(v).mean;
      return m;
    };
    const ConvergenceRatio r = convergence_ratio(mean_curve(hot_dist), mean_curve(cold_dist));
    if (r.hot_iteration >= 0) {
      out << "On the mean distance curves, the hot start is within 2 % of its final distance (" << format_value(r.target_mm)
          << " mm) at iteration " << r.hot_iteration << "; ";
      if (r.cold_reaches())
        out << "the cold start reaches that distance at iteration " << r.cold_iteration << ": ratio "
            << format_value(r.ratio()) << " (issue 16 asks <= 1/5: " << (r.ratio() <= 0.2 ? "met" : "not met") << ").\n\n";
      else
        out << "the cold start never reaches that distance (issue 16's <= 1/5: met).\n\n";
    }
  }
}

// The first iteration of a curve at or below `distance_mm` (-1: never).
int first_within(const std::map<int, double>& curve, double distance_mm) {
  for (const auto& [it, d] : curve)
    if (d <= distance_mm) return it;
  return -1;
}

void time_table(std::ostringstream& out, const Aggregates& a) {
  out << "## Time by method\n\n"
      << "CPU-side wall time of each row's own work (the initial surface included), summed over the rows, and of its "
         "tetrahedral meshing; rows run two at a time on two threads, and rows taken from the cache keep the time they "
         "took when computed.\n\n";
  out << header({"method", "rows", "surface s (sum)", "surface s (mean)", "tets", "tet s (sum)", "tet s (mean)"});
  double total = 0, total_tets = 0;
  for (const std::string& m : a.methods()) {
    const std::vector<double> s = a.values(kAllOrgans, m, Metric::seconds), t = a.values(kAllOrgans, m, Metric::tet_seconds);
    double sum = 0, tsum = 0;
    for (double v : s) sum += v;
    for (double v : t) tsum += v;
    total += sum;
    total_tets += tsum;
    out << join_row({m, std::to_string(a.cases(kAllOrgans, m)), format_value(sum), s.empty() ? kDash : format_value(sum / s.size()),
                     std::to_string(t.size()), format_value(tsum), t.empty() ? kDash : format_value(tsum / t.size())});
  }
  out << join_row({"**all**", "", format_value(total), "", "", format_value(total_tets), ""}) << "\n";
}

}  // namespace

double ConvergenceRatio::ratio() const {
  if (cold_iteration < 0) return 0;  // the cold start never gets there
  if (cold_iteration == 0) return hot_iteration == 0 ? 1 : std::numeric_limits<double>::infinity();
  return static_cast<double>(hot_iteration) / cold_iteration;
}

ConvergenceRatio convergence_ratio(const std::map<int, double>& hot, const std::map<int, double>& cold) {
  ConvergenceRatio r;
  if (hot.empty() || cold.empty()) return r;
  r.target_mm = 1.02 * hot.rbegin()->second;
  r.hot_iteration = first_within(hot, r.target_mm);
  r.cold_iteration = first_within(cold, r.target_mm);
  return r;
}

std::string format_value(double v) {
  if (!std::isfinite(v)) return kDash;
  char b[32];
  if (v != 0 && (std::fabs(v) >= 1e9 || std::fabs(v) < 1e-4)) std::snprintf(b, sizeof b, "%.3e", v);
  else if (std::fabs(v) >= 1000) std::snprintf(b, sizeof b, "%.0f", v);
  else std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string mean_ci_cell(const stats::Summary& s, const stats::PairedTest* test) {
  std::string cell = format_value(s.mean);
  if (test) cell += stats::significance_stars(test->p);
  if (s.n > 1) cell += " (" + format_value(s.ci_low) + "–" + format_value(s.ci_high) + ")";
  return cell;
}

std::string default_reference(const Aggregates& a) {
  for (const char* m : {"hybrid", "hot", "cold"})
    if (a.has_method(m)) return m;
  return a.methods().empty() ? "" : a.methods().front();
}

std::string tables_markdown(const Aggregates& a, const TablesContext& c) {
  std::ostringstream out;
  out << "# pelvimesh evaluate\n\n" << c.description << "\n\n";
  out << "Cells: mean (95% CI, Student t); `*` P < 0.05, `**` P < 0.01 (two-tailed paired t-test, pairs matched by scan, "
         "slice placement and organ); `—` not measured; rows marked `paper:` are the paper's own numbers (its private "
         "cohort, measured against its optimised reference, not against true surfaces).\n\n";
  table1(out, a, c);
  table2(out, a);
  table3(out, a, c);
  fig5(out, a);
  fig6(out, a);
  time_table(out, a);
  return out.str();
}

}  // namespace pm::eval
