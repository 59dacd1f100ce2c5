#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "common/error.h"
#include "common/statistics.h"

using namespace pm;

// Reference values computed independently with SciPy 1.10.1 (/usr/bin/python3):
//   scipy.stats.ttest_rel(a, b) -> (statistic, pvalue)
//   scipy.stats.t.ppf(q, df)
//   x.mean(), x.std(ddof=1), mean -/+ t.ppf(0.975, n-1) * sd / sqrt(n)
// Quantiles (and the CIs built on them) agree to ~1e-10 between Boost and SciPy, p-values closer.

TEST_CASE("statistics: paired t-test matches scipy.stats.ttest_rel") {
  const std::vector<double> a{0.81, 0.77, 0.90, 0.85, 0.79, 0.88, 0.83, 0.80};
  const std::vector<double> b{0.78, 0.75, 0.86, 0.86, 0.74, 0.85, 0.80, 0.79};
  const stats::PairedTest r = stats::paired_t_test(a, b);
  CHECK(r.n == 8);
  CHECK(r.df == 7);
  CHECK(r.t == doctest::Approx(3.818813079129866).epsilon(1e-12));
  CHECK(r.p == doctest::Approx(0.006552357148335986).epsilon(1e-10));
  // Swapping the samples flips t, not p.
  const stats::PairedTest s = stats::paired_t_test(b, a);
  CHECK(s.t == doctest::Approx(-r.t).epsilon(1e-12));
  CHECK(s.p == doctest::Approx(r.p).epsilon(1e-12));

  const stats::PairedTest r2 = stats::paired_t_test({1, 2, 3, 4, 5}, {1.1, 1.9, 3.2, 3.9, 5.3});
  CHECK(r2.t == doctest::Approx(-1.0).epsilon(1e-12));
  CHECK(r2.p == doctest::Approx(0.373900966300059).epsilon(1e-10));

  // A large t: the p-value comes from the upper tail directly (no 1 - cdf cancellation).
  const stats::PairedTest r3 = stats::paired_t_test({10.0, 11.0, 12.5, 13.0, 9.5, 10.2}, {1.0, 1.2, 1.1, 0.9, 1.3, 1.05});
  CHECK(r3.t == doctest::Approx(16.16151388659568).epsilon(1e-12));
  CHECK(r3.p == doctest::Approx(1.652881851032308e-05).epsilon(1e-8));
}

TEST_CASE("statistics: degenerate pairs and bad input") {
  const stats::PairedTest same = stats::paired_t_test({1, 2, 3}, {1, 2, 3});
  CHECK(same.t == 0);
  CHECK(same.p == 1);
  const stats::PairedTest shifted = stats::paired_t_test({2, 3, 4}, {1, 2, 3});
  CHECK(std::isinf(shifted.t));
  CHECK(shifted.p == 0);
  CHECK_THROWS_AS(stats::paired_t_test({1, 2}, {1}), InputError);
  CHECK_THROWS_AS(stats::paired_t_test({1}, {1}), InputError);
  CHECK_THROWS_AS(stats::paired_t_test({1, NAN}, {1, 2}), InputError);
  CHECK_THROWS_AS(stats::summarize({}), InputError);
  CHECK_THROWS_AS(stats::summarize({1, INFINITY}), InputError);
}

TEST_CASE("statistics: mean, SD and the t confidence interval match numpy/scipy") {
  const stats::Summary s = stats::summarize({0.81, 0.77, 0.90, 0.85, 0.79, 0.88, 0.83, 0.80});
  CHECK(s.n == 8);
  CHECK(s.mean == doctest::Approx(0.82875).epsilon(1e-14));
  CHECK(s.sd == doctest::Approx(0.04517821851923145).epsilon(1e-12));
  CHECK(s.ci_low == doctest::Approx(0.7909800641252676).epsilon(1e-9));
  CHECK(s.ci_high == doctest::Approx(0.8665199358747324).epsilon(1e-9));
  CHECK(s.min == 0.77);
  CHECK(s.max == 0.90);
  const stats::Summary one = stats::summarize({2.5});
  CHECK(one.sd == 0);
  CHECK(one.ci_low == 2.5);
  CHECK(one.ci_high == 2.5);
  CHECK(stats::student_t_quantile(0.975, 1) == doctest::Approx(12.706204736432095).epsilon(1e-10));
  CHECK(stats::student_t_quantile(0.975, 19) == doctest::Approx(2.093024054408263).epsilon(1e-9));
  CHECK(stats::student_t_quantile(0.995, 59) == doctest::Approx(2.6617587534986837).epsilon(1e-9));
  CHECK_THROWS_AS(stats::student_t_quantile(0.975, 0), InputError);
}

TEST_CASE("statistics: p-values printed as the paper prints them") {
  CHECK(stats::format_p(0.0065) == "<0.01");
  CHECK(stats::format_p(0.052) == "0.052");
  CHECK(stats::format_p(0.7716) == "0.772");
  CHECK(stats::format_p(NAN) == "n/a");
  CHECK(stats::significance_stars(0.0065) == "**");
  CHECK(stats::significance_stars(0.026) == "*");
  CHECK(stats::significance_stars(0.052) == "");
}
