// Learning-rate schedules: the rate for step t (0-based) from a base rate.
#pragma once

#include <algorithm>
#include <cmath>

namespace pm::optim {

// base * gamma^(floor(t / step_size))
struct StepSchedule {
  double base = 1e-3;
  int step_size = 100;
  double gamma = 0.5;
  double operator()(long t) const { return base * std::pow(gamma, static_cast<double>(t / step_size)); }
};

// Cosine annealing from base to min over total steps, with an optional linear warm-up; after
// `total` steps the rate stays at min.
struct CosineSchedule {
  double base = 1e-3;
  double min = 0.0;
  long total = 1000;
  long warmup = 0;
  double operator()(long t) const {
    if (t < warmup) return base * static_cast<double>(t + 1) / static_cast<double>(warmup);
    if (t >= total) return min;
    const double progress = static_cast<double>(t - warmup) / static_cast<double>(std::max(1L, total - warmup));
    return min + 0.5 * (base - min) * (1.0 + std::cos(3.14159265358979323846 * progress));
  }
};

}  // namespace pm::optim
