#include "tests/recon/evaluate/synthetic_rows.h"

#include <string>

namespace pm::test {

std::vector<eval::OrganResult> synthetic_rows() {
  std::vector<eval::OrganResult> rows;
  const std::vector<std::string> methods{"mc", "laplacian", "cold", "hot"};
  const std::vector<std::string> scans{"S0", "S1", "S2", "S3"};
  for (int s = 0; s < 4; ++s)
    for (const char* organ : {"bladder", "uterus"})
      for (int m = 0; m < 4; ++m) {
        eval::OrganResult r;
        r.scan = scans[static_cast<std::size_t>(s)];
        r.organ = organ;
        r.method = methods[static_cast<std::size_t>(m)];
        if (s == 3 && m == 0 && r.organ == "bladder") {
          r.error = "bad mask";
          rows.push_back(r);
          continue;
        }
        const double offset = 0.001 * ((s * 7 + m * 3) % 5);
        r[eval::Metric::cd] = 0.01 - 0.002 * m + offset;
        r[eval::Metric::dsc64] = 0.80 + 0.04 * m + offset;
        r[eval::Metric::nc] = 0.2 - 0.04 * m + offset;
        r[eval::Metric::elc] = 0.003 + offset;
        if (m > 0) r[eval::Metric::ls] = 0.01 + 0.001 * m + offset;
        r[eval::Metric::mean_distance] = 0.5 - 0.1 * m + offset;
        r[eval::Metric::seconds] = 1.0 + m;
        r[eval::Metric::fe_ready] = 1;
        if (m == 1 || m == 3) {
          r[eval::Metric::tets] = 1000 * (m + 1);
          r[eval::Metric::sicn_min] = 0.01 * m + offset;
          r[eval::Metric::sicn_worst10] = 0.02 * m + offset;
        }
        if (m >= 2)
          for (int it = 0; it <= 100; it += 50)
            r.curve.push_back({it, 0.5 + 0.004 * it * (m - 1) / 2 + offset, 2.0 - 0.01 * it + offset});
        rows.push_back(r);
      }
  return rows;
}

}  // namespace pm::test
