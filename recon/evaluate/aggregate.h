// The statistics of an evaluation (paper §2.7): per organ (or pooled over organs) and method,
// each metric's mean, SD and 95% CI (Student t) over the cases where it was measured, and the
// two-tailed paired t-test of a method against a reference method over the cases both measured
// (pairs matched by scan, placement and organ).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/statistics.h"
#include "recon/evaluate/result.h"

namespace pm::eval {

inline const std::string kAllOrgans = "";  // the organ argument for "pooled over organs"

class Aggregates {
public:
  explicit Aggregates(const std::vector<OrganResult>& rows);

  const std::vector<std::string>& organs() const { return organs_; }    // in order of appearance
  const std::vector<std::string>& methods() const { return methods_; }  // in order of appearance
  bool has_method(const std::string& method) const;

  // Finite values of `metric` of the rows that ran, in row order.
  std::vector<double> values(const std::string& organ, const std::string& method, Metric metric) const;
  // Nothing when no case has the metric.
  std::optional<stats::Summary> summary(const std::string& organ, const std::string& method, Metric metric) const;
  // Nothing when fewer than 2 cases have the metric for both methods, or method == reference.
  std::optional<stats::PairedTest> paired(const std::string& organ, const std::string& method, const std::string& reference,
                                          Metric metric) const;
  int cases(const std::string& organ, const std::string& method) const;     // rows
  int failures(const std::string& organ, const std::string& method) const;  // rows with an error
  int tet_failures(const std::string& organ, const std::string& method) const;

  // Fig. 6: the curve values of `method` at each logged iteration, over the cases with a curve.
  // field: dsc64 (true) or mean_distance (false).
  std::map<int, std::vector<double>> curve(const std::string& organ, const std::string& method, bool dsc) const;

private:
  std::vector<const OrganResult*> select(const std::string& organ, const std::string& method) const;
  std::vector<OrganResult> rows_;
  std::vector<std::string> organs_, methods_;
};

}  // namespace pm::eval
