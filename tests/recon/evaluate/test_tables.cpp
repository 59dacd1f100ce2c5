#include <doctest/doctest.h>

#include <map>
#include <sstream>
#include <vector>

#include "recon/evaluate/aggregate.h"
#include "recon/evaluate/tables.h"
#include "tests/recon/evaluate/synthetic_rows.h"

using namespace pm;

namespace {

// The overall-score cell of `method`'s first quality row (the one with the FE-ready "100.0").
std::string quality_score(const std::string& md, const std::string& method) {
  std::istringstream in(md);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| " + method + " |", 0) != 0 || line.find("| 100.0 |") == std::string::npos) continue;
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, '|');) cells.push_back(cell);
    return cells.size() >= 3 ? cells[cells.size() - 2].substr(1, cells[cells.size() - 2].size() - 2) : "";
  }
  return "no row";
}

}  // namespace

TEST_CASE("tables: mean (CI) cells with the paper's stars, p columns, the paper's rows, absent tables said") {
  const eval::Aggregates a(test::synthetic_rows());
  CHECK(eval::default_reference(a) == "hot");
  eval::TablesContext c;
  c.reference = eval::default_reference(a);
  c.description = "Synthetic rows.";
  const std::string md = eval::tables_markdown(a, c);
  CHECK(md.find("Synthetic rows.") != std::string::npos);
  CHECK(md.find("### bladder: fidelity") != std::string::npos);
  CHECK(md.find("### uterus: quality") != std::string::npos);
  CHECK(md.find("| mc | 3 (1 failed) |") != std::string::npos);
  // The reference row has "--" in its P columns; the cells are those of mean_ci_cell.
  const stats::Summary s = *a.summary("bladder", "cold", eval::Metric::dsc64);
  const auto t = a.paired("bladder", "cold", "hot", eval::Metric::dsc64);
  REQUIRE(t);
  const std::string cell = eval::mean_ci_cell(s, &*t);
  CHECK(md.find(cell + " | " + stats::format_p(t->p)) != std::string::npos);
  CHECK(md.find("paper: Ours (its network, vs its optimised reference) | 20 | 0.0055 (0.0048–0.0062)") != std::string::npos);
  CHECK(md.find("## Table 2") != std::string::npos);
  CHECK(md.find("Not run: needs the ablation models") != std::string::npos);
  CHECK(md.find("### Lowest element-wise value") != std::string::npos);
  CHECK(md.find("| laplacian | 8 |") != std::string::npos);  // pooled over both organs
  CHECK(md.find("paper: Humphrey |  | 0.0028** (0.0021–0.0035)") != std::string::npos);
  CHECK(md.find("Not run: needs the main (two-stage) model") != std::string::npos);
  CHECK(md.find("| 100 |") != std::string::npos);  // Fig. 6 checkpoint rows
  // Time by method: 8 rows of 4 s each (synthetic_rows: 1 + method index), 8 meshed in 0 s.
  CHECK(md.find("| hot | 8 | 32 | 4 | 0 | 0 | — |") != std::string::npos);
  // The overall score: for the methods with all five metrics (mc has no LS), or only those named.
  CHECK(md.find("overall score") != std::string::npos);
  CHECK(quality_score(md, "laplacian") != "—");
  CHECK(quality_score(md, "mc") == "—");
  c.score_methods = {"cold", "hot"};
  const std::string scored = eval::tables_markdown(a, c);
  CHECK(quality_score(scored, "laplacian") == "—");
  CHECK(quality_score(scored, "cold") != "—");
}

TEST_CASE("tables: number format") {
  CHECK(eval::format_value(0.00551) == "0.00551");
  CHECK(eval::format_value(0.98765) == "0.9877");
  CHECK(eval::format_value(3.2e-6) == "3.200e-06");
  CHECK(eval::format_value(24037) == "24037");
  CHECK(eval::format_value(NAN) == "—");
  stats::Summary s;
  s.n = 1;
  s.mean = 0.5;
  CHECK(eval::mean_ci_cell(s, nullptr) == "0.5");
  s.n = 3;
  s.ci_low = 0.25;
  s.ci_high = 0.75;
  stats::PairedTest t;
  t.p = 0.003;
  CHECK(eval::mean_ci_cell(s, &t) == "0.5** (0.25–0.75)");
}

TEST_CASE("tables: Fig. 6's ratio, hot within 2 % of its final distance against the cold start reaching it") {
  // hot: 1.0 -> 0.5 at 10, 0.505 at 20 (within 2 % of its last value, 0.5), 0.5 at 30.
  const std::map<int, double> hot{{0, 1.0}, {10, 0.52}, {20, 0.505}, {30, 0.5}};
  // cold reaches 0.51 (1.02 x 0.5) first at iteration 100.
  const std::map<int, double> cold{{0, 3.0}, {50, 0.6}, {100, 0.51}, {200, 0.4}};
  const eval::ConvergenceRatio r = eval::convergence_ratio(hot, cold);
  CHECK(r.target_mm == doctest::Approx(0.51));
  CHECK(r.hot_iteration == 20);
  CHECK(r.cold_iteration == 100);
  CHECK(r.ratio() == doctest::Approx(0.2));
  // A cold start that never gets there; an empty curve.
  const eval::ConvergenceRatio never = eval::convergence_ratio(hot, {{0, 3.0}, {100, 0.9}});
  CHECK_FALSE(never.cold_reaches());
  CHECK(never.ratio() == 0);
  CHECK(eval::convergence_ratio({}, cold).hot_iteration == -1);
  // The synthetic rows' tables say it for each organ with curves.
  const eval::Aggregates a(test::synthetic_rows());
  eval::TablesContext c;
  c.reference = eval::default_reference(a);
  const std::string md = eval::tables_markdown(a, c);
  CHECK(md.find("within 2 % of its final distance") != std::string::npos);
}
