// Descriptive statistics and the paired t-test of the paper's tables (paper §2.7: means with 95%
// confidence intervals, two-tailed paired t-tests). The Student-t distribution is Boost.Math's
// (the one file of ours that includes it); nothing here is hand-written special-function code.
//
// Non-finite values (NaN: a metric that could not be computed) are the caller's to drop: every
// function below throws InputError on them, so a missing value never becomes a silent zero.
#pragma once

#include <string>
#include <vector>

namespace pm::stats {

struct Summary {
  int n = 0;
  double mean = 0, sd = 0;          // sd: sample standard deviation (n - 1); 0 when n == 1
  double ci_low = 0, ci_high = 0;   // mean -/+ t_{0.975, n-1} sd / sqrt(n); the mean itself when n == 1
  double min = 0, max = 0;
};

// Throws InputError when `values` is empty or holds a non-finite value.
Summary summarize(const std::vector<double>& values, double confidence = 0.95);

struct PairedTest {
  int n = 0;                   // pairs
  double mean_difference = 0;  // mean of a_i - b_i
  double t = 0;                // mean_difference / (sd of the differences / sqrt(n))
  int df = 0;                  // n - 1
  // Two-tailed p-value, 2 P(T_{n-1} > |t|). Identical pairs (all differences zero) give p = 1;
  // differences that are all equal but not zero (sd 0, t infinite) give p = 0.
  double p = 1;
};

// a[i] and b[i] are one case measured two ways. Throws InputError on sizes that differ, fewer
// than 2 pairs, or a non-finite value.
PairedTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b);

// The quantile of Student's t with `df` degrees of freedom (df >= 1), e.g. 0.975 for a 95% CI.
double student_t_quantile(double probability, int df);

// A p-value as the paper prints it: "<0.01" below 0.01, otherwise three decimals ("0.052").
std::string format_p(double p);
// Its significance marks: "**" below 0.01, "*" below 0.05, "" otherwise.
std::string significance_stars(double p);

}  // namespace pm::stats
