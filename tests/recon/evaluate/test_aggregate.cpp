#include <doctest/doctest.h>

#include "common/statistics.h"
#include "recon/evaluate/aggregate.h"
#include "tests/recon/evaluate/synthetic_rows.h"

using namespace pm;
using eval::Metric;

TEST_CASE("aggregates: summaries over the rows that ran, paired tests matched by case, pooled organs") {
  const std::vector<eval::OrganResult> rows = test::synthetic_rows();
  const eval::Aggregates a(rows);
  CHECK(a.organs() == std::vector<std::string>{"bladder", "uterus"});
  CHECK(a.methods() == std::vector<std::string>{"mc", "laplacian", "cold", "hot"});
  CHECK(a.cases("bladder", "mc") == 4);
  CHECK(a.failures("bladder", "mc") == 1);
  CHECK(a.failures(eval::kAllOrgans, "mc") == 1);
  CHECK(a.values("bladder", "mc", Metric::cd).size() == 3);  // the failed row is left out
  CHECK(a.values(eval::kAllOrgans, "cold", Metric::cd).size() == 8);
  CHECK_FALSE(a.summary("bladder", "mc", Metric::ls));  // never measured
  // A summary is stats::summarize of the values; a paired test pairs by scan (S3 has no mc row).
  std::vector<double> cold, hot;
  for (const eval::OrganResult& r : rows)
    if (r.organ == "bladder" && r.scan != "S3") {
      if (r.method == "mc") cold.push_back(r[Metric::dsc64]);
      if (r.method == "hot") hot.push_back(r[Metric::dsc64]);
    }
  const auto t = a.paired("bladder", "mc", "hot", Metric::dsc64);
  REQUIRE(t);
  CHECK(t->n == 3);
  const stats::PairedTest expected = stats::paired_t_test(cold, hot);
  CHECK(t->t == expected.t);
  CHECK(t->p == expected.p);
  CHECK(a.summary("bladder", "mc", Metric::dsc64)->mean == doctest::Approx(stats::summarize(cold).mean));
  CHECK_FALSE(a.paired("bladder", "hot", "hot", Metric::dsc64));
  CHECK_FALSE(a.paired("bladder", "mc", "hot", Metric::ls));
  const auto curve = a.curve("uterus", "hot", true);
  REQUIRE(curve.size() == 3);
  CHECK(curve.at(50).size() == 4);
  CHECK(a.curve("uterus", "mc", true).empty());
}
