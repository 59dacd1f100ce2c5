// The machine-readable outputs of `pelvimesh evaluate`:
//   cases.csv     one row per scan x placement x organ x method, every metric (metric_infos()
//                 order; empty cell = not measured), the error texts last
//   summary.json  per organ (and "all": pooled) and method: rows, failures, and per metric n,
//                 mean, sd, ci95, min, max and the paired t-test against the reference method;
//                 the Fig. 6 curves' means per iteration; the run's description
#pragma once

#include <string>
#include <vector>

#include "common/json.h"
#include "recon/evaluate/aggregate.h"
#include "recon/evaluate/measure.h"
#include "recon/evaluate/result.h"

namespace pm::eval {

std::string cases_csv(const std::vector<OrganResult>& rows);

struct SummaryContext {
  std::string reference;  // method of the paired tests
  Json run = Json::object();  // command, inputs, options, machine, times
};
Json summary_json(const Aggregates& a, const SummaryContext& context);

// Every file of a report, with fixed names (so that a caller can declare them before the run):
// tables.md, cases.csv, summary.json, fig6_dsc.svg, fig6_distance.svg, box_distance.svg,
// box_native_dsc.svg. A figure without data is an SVG saying so.
struct ReportContext {
  std::string reference;    // "" : default_reference (tables.h)
  std::string description;  // the paragraph atop tables.md
  Json run = Json::object();
  TetSettings tet_settings = TetSettings::paper;
  std::vector<std::string> score_methods;  // TablesContext::score_methods
};
struct ReportFile {
  std::string name, content;
};
const std::vector<std::string>& report_file_names();
std::vector<ReportFile> report_files(const std::vector<OrganResult>& rows, const ReportContext& context);

}  // namespace pm::eval
