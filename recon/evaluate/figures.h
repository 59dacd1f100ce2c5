// SVG figures of `pelvimesh evaluate` (common/svg.h), viewable in any browser:
//   Fig. 6   DSC (or distance to the truth) against the iteration, per organ, cold start dashed
//            and hot start solid, mean line with a 95% CI band (Student t; no band for n < 2)
//   box plot one box per method within each organ group: median, quartiles (linear
//            interpolation), whiskers to the furthest value within 1.5 IQR, the rest as dots
// Each returns "" when there is nothing to draw (no curve, no value).
#pragma once

#include <string>

#include "recon/evaluate/aggregate.h"

namespace pm::eval {

std::string convergence_figure(const Aggregates& a, bool dsc);
std::string box_plot_figure(const Aggregates& a, Metric metric, const std::string& title);

// Ticks for [lo, hi]: a step of 1, 2 or 5 x 10^k giving about `target` intervals, from the first
// multiple of the step >= lo to the last <= hi (hi > lo).
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

}  // namespace pm::eval
