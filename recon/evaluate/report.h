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
#include "recon/evaluate/result.h"

namespace pm::eval {

std::string cases_csv(const std::vector<OrganResult>& rows);

struct SummaryContext {
  std::string reference;  // method of the paired tests
  Json run = Json::object();  // command, inputs, options, machine, times
};
Json summary_json(const Aggregates& a, const SummaryContext& context);

}  // namespace pm::eval
