#include "recon/evaluate/aggregate.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace pm::eval {

namespace {

void add_unique(std::vector<std::string>& list, const std::string& s) {
  if (std::find(list.begin(), list.end(), s) == list.end()) list.push_back(s);
}

using CaseId = std::tuple<std::string, int, std::string>;
CaseId case_id(const OrganResult& r) { return {r.scan, r.placement, r.organ}; }

}  // namespace

Aggregates::Aggregates(const std::vector<OrganResult>& rows) : rows_(rows) {
  for (const OrganResult& r : rows_) {
    add_unique(organs_, r.organ);
    add_unique(methods_, r.method);
  }
}

bool Aggregates::has_method(const std::string& method) const {
  return std::find(methods_.begin(), methods_.end(), method) != methods_.end();
}

std::vector<const OrganResult*> Aggregates::select(const std::string& organ, const std::string& method) const {
  std::vector<const OrganResult*> out;
  for (const OrganResult& r : rows_)
    if (r.method == method && (organ == kAllOrgans || r.organ == organ)) out.push_back(&r);
  return out;
}

std::vector<double> Aggregates::values(const std::string& organ, const std::string& method, Metric metric) const {
  std::vector<double> v;
  for (const OrganResult* r : select(organ, method))
    if (r->ok() && std::isfinite((*r)[metric])) v.push_back((*r)[metric]);
  return v;
}

std::optional<stats::Summary> Aggregates::summary(const std::string& organ, const std::string& method, Metric metric) const {
  const std::vector<double> v = values(organ, method, metric);
  if (v.empty()) return std::nullopt;
  return stats::summarize(v);
}

std::optional<stats::PairedTest> Aggregates::paired(const std::string& organ, const std::string& method,
                                                    const std::string& reference, Metric metric) const {
  if (method == reference) return std::nullopt;
  std::map<CaseId, double> ref;
  for (const OrganResult* r : select(organ, reference))
    if (r->ok() && std::isfinite((*r)[metric])) ref[case_id(*r)] = (*r)[metric];
  std::vector<double> a, b;
  for (const OrganResult* r : select(organ, method)) {
    if (!r->ok() || !std::isfinite((*r)[metric])) continue;
    const auto it = ref.find(case_id(*r));
    if (it == ref.end()) continue;
    a.push_back((*r)[metric]);
    b.push_back(it->second);
  }
  if (a.size() < 2) return std::nullopt;
  return stats::paired_t_test(a, b);
}

int Aggregates::cases(const std::string& organ, const std::string& method) const {
  return static_cast<int>(select(organ, method).size());
}

int Aggregates::failures(const std::string& organ, const std::string& method) const {
  int n = 0;
  for (const OrganResult* r : select(organ, method)) n += r->ok() ? 0 : 1;
  return n;
}

int Aggregates::tet_failures(const std::string& organ, const std::string& method) const {
  int n = 0;
  for (const OrganResult* r : select(organ, method)) n += r->tet_error.empty() ? 0 : 1;
  return n;
}

std::map<int, std::vector<double>> Aggregates::curve(const std::string& organ, const std::string& method, bool dsc) const {
  std::map<int, std::vector<double>> out;
  for (const OrganResult* r : select(organ, method)) {
    if (!r->ok()) continue;
    for (const CurvePoint& p : r->curve) {
      const double v = dsc ? p.dsc64 : p.mean_distance;
      if (std::isfinite(v)) out[p.iteration].push_back(v);
    }
  }
  return out;
}

}  // namespace pm::eval
