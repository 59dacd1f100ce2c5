#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/parallel.h"
#include "recon/evaluate/case_list.h"
#include "recon/evaluate/runner.h"
#include "tests/recon/evaluate/eval_fixture.h"

using namespace pm;
namespace fs = std::filesystem;

namespace {

eval::Models load_models(const test::EvalFixture& f) {
  eval::Models m;
  m.main = std::make_unique<recon::TrainedModel>(recon::load_trained_model(f.model));
  return m;
}

eval::EvaluateOptions quick_options(const std::string& cache) {
  eval::EvaluateOptions o;
  o.methods = eval::select_methods("mc,laplacian,interp,cold,network,hybrid,hot", true, {});
  o.method = test::quick_method_options();
  o.method.hybrid_iterations = 10;
  o.tet_scans = 1;
  o.tet_methods = {"laplacian", "cold"};
  o.cache_dir = cache;
  return o;
}

// The rows without their times (the only values that may differ between two runs).
std::string without_times(std::vector<eval::OrganResult> rows) {
  std::string s;
  for (eval::OrganResult& r : rows) {
    r[eval::Metric::seconds] = r[eval::Metric::tet_seconds] = 0;
    s += eval::serialize(r);
  }
  return s;
}

const eval::OrganResult& row(const eval::Evaluation& e, const std::string& organ, const std::string& method) {
  for (const eval::OrganResult& r : e.rows)
    if (r.organ == organ && r.method == method) return r;
  FAIL("no row " << organ << " " << method);
  return e.rows.front();
}

}  // namespace

TEST_CASE("evaluation runner: every organ x method, a failing organ reported, cached, thread-count independent") {
  test::EvalFixture f("test_eval_runner");
  const eval::CaseList cases = eval::load_cases(f.manifest);
  eval::Models models = load_models(f);
  const std::string cache = (f.dir / "cache").string();
  const eval::EvaluateOptions options = quick_options(cache);
  std::vector<int> done;
  const eval::Evaluation first = eval::run_evaluation(cases, models, options, [&](const eval::Progress& p) {
    done.push_back(p.done);
    CHECK(p.total == 21);
  });
  REQUIRE(first.rows.size() == 21);  // 3 organs x 7 methods
  CHECK(done.size() == 21);
  CHECK(done.back() == 21);
  CHECK(first.computed == 21);
  CHECK(first.cached == 0);
  CHECK(first.failed == 7);  // the absent label, every method (the hybrid of the other two ran)
  for (const eval::OrganResult& r : first.rows) {
    INFO(r.organ << " " << r.method << " " << r.error);
    if (r.organ == "rectum") {
      CHECK(r.error.find("label") != std::string::npos);
      CHECK(std::isnan(r[eval::Metric::nc]));
      continue;
    }
    REQUIRE(r.ok());
    CHECK(r[eval::Metric::nc] >= 0);
    CHECK(r[eval::Metric::elc] > 0);
    CHECK(r[eval::Metric::native_dsc] > 0.5);
    CHECK(r[eval::Metric::seconds] >= 0);
    // Truth measures only where the truth is known.
    CHECK(std::isnan(r[eval::Metric::cd]) == (r.organ == "uterus"));
    CHECK(std::isnan(r[eval::Metric::mean_distance]) == (r.organ == "uterus"));
  }
  const eval::OrganResult& mc = row(first, "bladder", "mc");
  CHECK(mc[eval::Metric::native_dsc] == 1.0);    // marching cubes reproduces the mask voxels
  CHECK(std::isnan(mc[eval::Metric::ls]));       // no "before" mesh
  CHECK(mc[eval::Metric::dsc64] > 0.9);
  CHECK(mc[eval::Metric::cd_mm2] == doctest::Approx(mc[eval::Metric::cd] / std::pow(1.0 / 28.0, 2)).epsilon(0.05));
  CHECK(mc[eval::Metric::fe_ready] == 1);
  // A smoother smooths: lower NC than the staircase, an LS against its input.
  const eval::OrganResult& lap = row(first, "bladder", "laplacian");
  CHECK(lap[eval::Metric::nc] < mc[eval::Metric::nc]);
  CHECK(lap[eval::Metric::ls] > 0);
  CHECK(lap[eval::Metric::tets] > 0);  // Table 3 subset
  CHECK(lap.tet_error.empty());
  CHECK(lap[eval::Metric::sicn_min] <= lap[eval::Metric::sicn_worst10]);
  CHECK(std::isnan(mc[eval::Metric::tets]));  // not a tet method
  // The fits carry a curve (every 10 of 40 iterations, and the end), the template's vertex count.
  const eval::OrganResult& cold = row(first, "bladder", "cold");
  CHECK(cold[eval::Metric::vertices] == 642);
  CHECK(cold[eval::Metric::tets] > 0);
  REQUIRE(cold.curve.size() >= 5);
  CHECK(cold.curve.back().iteration == 40);
  CHECK(cold.curve.back().dsc64 > cold.curve.front().dsc64);
  CHECK(row(first, "bladder", "hot").curve.size() >= 5);
  CHECK(row(first, "uterus", "cold").curve.empty());  // no truth, no curve
  CHECK(row(first, "bladder", "network")[eval::Metric::vertices] == 642);
  CHECK(row(first, "uterus", "hybrid")[eval::Metric::vertices] == 642);
  // The iterations each fit ran: the cold fit's 40; the hybrid's 10, or the cold fit's 40 for a
  // far start (the untrained model's start may be one); none for a surface without a fit.
  CHECK(cold[eval::Metric::iterations] == 40);
  CHECK(row(first, "bladder", "hot")[eval::Metric::iterations] == 40);
  for (const char* organ : {"bladder", "uterus"}) {
    const double h = row(first, organ, "hybrid")[eval::Metric::iterations];
    CHECK((h == 10 || h == 40));
  }
  CHECK(std::isnan(mc[eval::Metric::iterations]));
  CHECK(std::isnan(row(first, "bladder", "network")[eval::Metric::iterations]));
  CHECK(row(first, "rectum", "hybrid").error.find("label") != std::string::npos);

  {  // a rerun takes every row from the cache, the same rows
    const eval::Evaluation again = eval::run_evaluation(cases, models, options);
    CHECK(again.cached == 21);
    CHECK(again.computed == 0);
    CHECK(eval::serialize(again.rows[3]) == eval::serialize(first.rows[3]));
    CHECK(without_times(again.rows) == without_times(first.rows));
  }
  {  // a damaged cache file is recomputed
    INFO("damaged cache file");
    int damaged = 0;
    for (const auto& e : fs::recursive_directory_iterator(cache))
      if (e.is_regular_file() && damaged++ == 0) {
        std::ofstream(e.path()) << "scan x\n";  // truncated
      }
    const eval::Evaluation again = eval::run_evaluation(cases, models, options);
    CHECK(again.computed == 1);
    CHECK(without_times(again.rows) == without_times(first.rows));
  }
  {  // a changed fit option recomputes the template methods only
    INFO("changed fit option");
    eval::EvaluateOptions changed = options;
    changed.method.fit.iterations = 30;
    const eval::Evaluation again = eval::run_evaluation(cases, models, changed);
    CHECK(again.computed == 6);  // cold, hot x 3 organs
    CHECK(again.cached == 15);
    CHECK(row(again, "bladder", "cold").curve.back().iteration == 30);
  }
  {  // one thread, no cache: the same rows
    INFO("one thread");
    eval::EvaluateOptions serial = options;
    serial.cache_dir.clear();
    ThreadLimit limit(1);
    const eval::Evaluation one = eval::run_evaluation(cases, models, serial);
    CHECK(one.cached == 0);
    CHECK(without_times(one.rows) == without_times(first.rows));
  }
}

TEST_CASE("evaluation runner: a second slice placement re-rasterises the truth, needs every organ's truth") {
  test::EvalFixture f("test_eval_placement");
  eval::CaseList cases = eval::load_cases(f.manifest);
  cases.scans[0].organs.resize(1);  // the bladder only: it has a truth
  eval::Models models;
  eval::EvaluateOptions options;
  options.methods = eval::select_methods("mc", false, {});
  options.method = test::quick_method_options();
  options.placements = 2;
  options.tet_scans = 0;
  const eval::Evaluation e = eval::run_evaluation(cases, models, options);
  REQUIRE(e.rows.size() == 2);
  CHECK(e.rows[0].placement == 0);
  CHECK(e.rows[1].placement == 1);
  REQUIRE(e.rows[1].ok());
  CHECK(e.rows[1][eval::Metric::dsc64] > 0.9);
  CHECK(e.rows[1][eval::Metric::mean_distance] != e.rows[0][eval::Metric::mean_distance]);  // other slices
  cases = eval::load_cases(f.manifest);
  const eval::Evaluation missing = eval::run_evaluation(cases, models, options);
  for (const eval::OrganResult& r : missing.rows)
    if (r.placement == 1) CHECK(r.error.find("needs the true surface") != std::string::npos);
}
