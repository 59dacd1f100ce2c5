#include "common/statistics.h"

#include <boost/math/distributions/students_t.hpp>

#include <cmath>
#include <cstdio>

#include "common/error.h"

namespace pm::stats {

namespace {

void require_finite(const std::vector<double>& values, const char* what) {
  for (double v : values)
    if (!std::isfinite(v)) throw InputError(std::string(what) + ": a value is not finite");
}

// Sum in index order (deterministic), then the two-pass variance.
double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double sd_of(const std::vector<double>& v, double mean) {
  if (v.size() < 2) return 0;
  double s = 0;
  for (double x : v) s += (x - mean) * (x - mean);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace

double student_t_quantile(double probability, int df) {
  if (df < 1) throw InputError("student_t_quantile: degrees of freedom must be >= 1");
  if (!(probability > 0 && probability < 1)) throw InputError("student_t_quantile: probability must be in (0, 1)");
  return boost::math::quantile(boost::math::students_t_distribution<double>(df), probability);
}

Summary summarize(const std::vector<double>& values, double confidence) {
  if (values.empty()) throw InputError("summarize: no values");
  if (!(confidence > 0 && confidence < 1)) throw InputError("summarize: confidence must be in (0, 1)");
  require_finite(values, "summarize");
  Summary s;
  s.n = static_cast<int>(values.size());
  s.mean = mean_of(values);
  s.sd = sd_of(values, s.mean);
  s.min = s.max = values[0];
  for (double v : values) {
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.ci_low = s.ci_high = s.mean;
  if (s.n > 1) {
    const double half = student_t_quantile(0.5 + confidence / 2, s.n - 1) * s.sd / std::sqrt(static_cast<double>(s.n));
    s.ci_low = s.mean - half;
    s.ci_high = s.mean + half;
  }
  return s;
}

PairedTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) throw InputError("paired t-test: the two samples differ in size");
  if (a.size() < 2) throw InputError("paired t-test: at least 2 pairs are needed");
  require_finite(a, "paired t-test");
  require_finite(b, "paired t-test");
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  PairedTest r;
  r.n = static_cast<int>(d.size());
  r.df = r.n - 1;
  r.mean_difference = mean_of(d);
  const double sd = sd_of(d, r.mean_difference);
  if (sd == 0) {
    r.t = r.mean_difference == 0 ? 0 : std::copysign(INFINITY, r.mean_difference);
    r.p = r.mean_difference == 0 ? 1 : 0;
    return r;
  }
  r.t = r.mean_difference / (sd / std::sqrt(static_cast<double>(r.n)));
  // 2 P(T > |t|) through the complement, which keeps tiny p-values accurate.
  r.p = 2 * boost::math::cdf(boost::math::complement(boost::math::students_t_distribution<double>(r.df), std::fabs(r.t)));
  r.p = std::min(1.0, r.p);
  return r;
}

std::string format_p(double p) {
  if (!std::isfinite(p)) return "n/a";
  if (p < 0.01) return "<0.01";
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%.3f", p);
  return buffer;
}

std::string significance_stars(double p) {
  if (!std::isfinite(p)) return "";
  if (p < 0.01) return "**";
  if (p < 0.05) return "*";
  return "";
}

}  // namespace pm::stats
