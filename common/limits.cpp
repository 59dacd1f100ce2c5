#include "common/limits.h"

#include <cmath>
#include <cstdio>

#include "common/error.h"

namespace pm {

namespace {

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, v < 1e6 ? "%.0f" : "%.3g", v);
  return buffer;
}

}  // namespace

double check_limit(double amount, double limit, const std::string& name, const std::string& what,
                   const std::string& unit, const std::string& detail) {
  if (std::isfinite(amount) && amount <= limit) return amount;
  const std::string how_much = std::isfinite(amount) ? number(amount) : "an unbounded number of";
  throw LimitError(what + " " + how_much + " " + unit + detail + ", above the limit of " + number(limit) + " " + unit,
                   name);
}

}  // namespace pm
