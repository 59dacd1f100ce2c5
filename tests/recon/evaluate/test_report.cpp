#include <doctest/doctest.h>

#include <algorithm>

#include <sstream>

#include "common/json.h"
#include "recon/evaluate/aggregate.h"
#include "recon/evaluate/report.h"
#include "tests/recon/evaluate/synthetic_rows.h"

using namespace pm;

TEST_CASE("report: cases.csv has one line per row and every metric column; summary.json holds the statistics") {
  const std::vector<eval::OrganResult> rows = test::synthetic_rows();
  const std::string csv = eval::cases_csv(rows);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  const auto columns = std::count(line.begin(), line.end(), ',') + 1;
  CHECK(columns == 4 + eval::kMetricCount + 2);
  int lines = 0;
  while (std::getline(in, line)) {
    ++lines;
    CHECK(std::count(line.begin(), line.end(), ',') + 1 == columns);
  }
  CHECK(lines == static_cast<int>(rows.size()));
  CHECK(csv.find("S3,0,bladder,mc,,,") != std::string::npos);  // a failed row: empty metrics
  CHECK(csv.find(",bad mask,") != std::string::npos);

  const eval::Aggregates a(rows);
  eval::SummaryContext c;
  c.reference = "hot";
  const Json j = Json::parse(eval::summary_json(a, c).dump(2), "summary.json");
  CHECK(j.at("reference_method").as_string() == "hot");
  const Json& cold = j.at("organs").at("bladder").at("cold");
  CHECK(cold.at("rows").as_int() == 4);
  CHECK(cold.at("metrics").at("dsc64").at("n").as_int() == 4);
  CHECK(cold.at("metrics").at("dsc64").at("mean").as_number() ==
        doctest::Approx(a.summary("bladder", "cold", eval::Metric::dsc64)->mean));
  CHECK(cold.at("metrics").at("dsc64").at("paired_t_vs_reference").at("p").as_number() ==
        doctest::Approx(a.paired("bladder", "cold", "hot", eval::Metric::dsc64)->p));
  CHECK(cold.at("curves").at("dsc64").elements().size() == 3);
  CHECK(j.at("organs").at("all").at("mc").at("failed").as_int() == 1);
  CHECK(j.at("organs").at("bladder").at("hot").at("metrics").at("dsc64").find("paired_t_vs_reference") == nullptr);
}
