// Test helper: evaluation rows with known values, no reconstruction (for the statistics,
// tables, figures and reports).
#pragma once

#include <vector>

#include "recon/evaluate/result.h"

namespace pm::test {

// 4 scans x organs {bladder, uterus} x methods {mc, laplacian, cold, hot}: metric value = a
// per-method level + a per-scan offset (deterministic), curves for cold and hot, tets for
// laplacian and hot; scan S3's mc bladder row failed.
std::vector<eval::OrganResult> synthetic_rows();

}  // namespace pm::test
