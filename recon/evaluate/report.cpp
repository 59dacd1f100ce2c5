#include "recon/evaluate/report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/svg.h"
#include "recon/evaluate/figures.h"
#include "recon/evaluate/tables.h"

namespace pm::eval {

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += "\"\"";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out + "\"";
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

Json summary_json(const stats::Summary& s) {
  Json j = Json::object();
  j["n"] = s.n;
  j["mean"] = s.mean;
  j["sd"] = s.sd;
  j["ci95"] = Json::array({s.ci_low, s.ci_high});
  j["min"] = s.min;
  j["max"] = s.max;
  return j;
}

}  // namespace

std::string cases_csv(const std::vector<OrganResult>& rows) {
  std::ostringstream out;
  out << "scan,placement,organ,method";
  for (const MetricInfo& m : metric_infos()) out << ',' << m.key;
  out << ",error,tet_error\n";
  for (const OrganResult& r : rows) {
    out << csv_field(r.scan) << ',' << r.placement << ',' << csv_field(r.organ) << ',' << csv_field(r.method);
    for (const MetricInfo& m : metric_infos()) out << ',' << csv_number(r[m.metric]);
    out << ',' << csv_field(r.error) << ',' << csv_field(r.tet_error) << '\n';
  }
  return out.str();
}

Json summary_json(const Aggregates& a, const SummaryContext& context) {
  Json j = Json::object();
  j["run"] = context.run;
  j["reference_method"] = context.reference;
  Json organs = Json::object();
  std::vector<std::string> groups = a.organs();
  groups.push_back(kAllOrgans);
  for (const std::string& organ : groups) {
    Json methods = Json::object();
    for (const std::string& m : a.methods()) {
      Json mj = Json::object();
      mj["rows"] = a.cases(organ, m);
      mj["failed"] = a.failures(organ, m);
      mj["tet_failed"] = a.tet_failures(organ, m);
      Json metrics = Json::object();
      for (const MetricInfo& info : metric_infos()) {
        const std::optional<stats::Summary> s = a.summary(organ, m, info.metric);
        if (!s) continue;
        Json x = summary_json(*s);
        if (const auto t = a.paired(organ, m, context.reference, info.metric)) {
          Json p = Json::object();
          p["n"] = t->n;
          p["mean_difference"] = t->mean_difference;
          p["t"] = t->t;
          p["df"] = t->df;
          p["p"] = t->p;
          x["paired_t_vs_reference"] = p;
        }
        metrics[info.key] = x;
      }
      mj["metrics"] = metrics;
      Json curves = Json::object();
      for (bool dsc : {true, false}) {
        const auto curve = a.curve(organ, m, dsc);
        if (curve.empty()) continue;
        Json points = Json::array();
        for (const auto& [it, values] : curve) {
          const stats::Summary s = stats::summarize(values);
          Json p = Json::object();
          p["iteration"] = it;
          p["n"] = s.n;
          p["mean"] = s.mean;
          p["ci95"] = Json::array({s.ci_low, s.ci_high});
          points.push_back(p);
        }
        curves[dsc ? "dsc64" : "mean_distance_mm"] = points;
      }
      if (curves.is_object() && !curves.dump().empty() && curves.dump() != "{}") mj["curves"] = curves;
      methods[m] = mj;
    }
    organs[organ == kAllOrgans ? "all" : organ] = methods;
  }
  j["organs"] = organs;
  return j;
}

const std::vector<std::string>& report_file_names() {
  static const std::vector<std::string> names{"tables.md",      "cases.csv",       "summary.json",      "fig6_dsc.svg",
                                              "fig6_distance.svg", "box_distance.svg", "box_native_dsc.svg"};
  return names;
}

std::vector<ReportFile> report_files(const std::vector<OrganResult>& rows, const ReportContext& context) {
  const Aggregates a(rows);
  const std::string reference = context.reference.empty() ? default_reference(a) : context.reference;
  auto figure = [](std::string svg, const std::string& title, const std::string& missing) {
    if (!svg.empty()) return svg;
    Svg empty(480, 120);
    empty.title(title);
    empty.text(240, 50, title, text_style(14, TextAnchor::middle));
    empty.text(240, 80, missing, text_style(12, TextAnchor::middle));
    return empty.str();
  };
  TablesContext tables;
  tables.reference = reference;
  tables.description = context.description;
  tables.tet_settings = context.tet_settings;
  tables.score_methods = context.score_methods;
  SummaryContext summary;
  summary.reference = reference;
  summary.run = context.run;
  return {
      {"tables.md", tables_markdown(a, tables)},
      {"cases.csv", cases_csv(rows)},
      {"summary.json", summary_json(a, summary).dump(2) + "\n"},
      {"fig6_dsc.svg", figure(convergence_figure(a, true), "Fig. 6: DSC vs iteration",
                              "no curve: needs the cold method and cases with a true surface")},
      {"fig6_distance.svg", figure(convergence_figure(a, false), "Fig. 6: distance vs iteration",
                                   "no curve: needs the cold method and cases with a true surface")},
      {"box_distance.svg", figure(box_plot_figure(a, Metric::mean_distance, "Mean distance to the true surface (mm)"),
                                  "Mean distance to the true surface", "no case with a true surface")},
      {"box_native_dsc.svg", figure(box_plot_figure(a, Metric::native_dsc, "DSC against the mask (native grid)"),
                                    "DSC against the mask", "no value")},
  };
}

}  // namespace pm::eval
