#include <doctest/doctest.h>

#include <cmath>

#include "common/error.h"
#include "recon/evaluate/result.h"

using namespace pm;

TEST_CASE("evaluation row: the cache's text form reads back bit for bit, NaN and escapes included") {
  eval::OrganResult r;
  r.scan = "P001";
  r.placement = 2;
  r.organ = "bladder";
  r.method = "cold";
  r.tet_error = "gmsh: mesh: Invalid boundary mesh\nline two \\ backslash";
  r[eval::Metric::cd] = 1.0 / 3.0;
  r[eval::Metric::dsc64] = 0.987654321987654321;
  r[eval::Metric::sicn_min] = -1e-300;
  r[eval::Metric::vertices] = 2562;
  r.curve.push_back({0, 0.5, 2.25});
  r.curve.push_back({50, NAN, 1e-17});
  const eval::OrganResult back = eval::parse_result(eval::serialize(r), "x.txt");
  CHECK(back.scan == r.scan);
  CHECK(back.placement == 2);
  CHECK(back.organ == r.organ);
  CHECK(back.method == r.method);
  CHECK(back.error.empty());
  CHECK(back.tet_error == r.tet_error);
  for (int m = 0; m < eval::kMetricCount; ++m) {
    const double a = r.values[static_cast<std::size_t>(m)], b = back.values[static_cast<std::size_t>(m)];
    CHECK((std::isnan(a) ? std::isnan(b) : a == b));
  }
  REQUIRE(back.curve.size() == 2);
  CHECK(back.curve[1].iteration == 50);
  CHECK(std::isnan(back.curve[1].dsc64));
  CHECK(back.curve[1].mean_distance == 1e-17);
  CHECK(eval::serialize(back) == eval::serialize(r));
  // Every metric has a distinct key.
  for (int a = 0; a < eval::kMetricCount; ++a)
    for (int b = a + 1; b < eval::kMetricCount; ++b)
      CHECK(std::string(eval::metric_infos()[a].key) != eval::metric_infos()[b].key);
}

TEST_CASE("evaluation row: truncated or foreign text is refused naming the file") {
  const std::string good = eval::serialize(eval::OrganResult{});
  CHECK_THROWS_WITH_AS(eval::parse_result(good.substr(0, good.size() - 4), "c.txt"), doctest::Contains("c.txt: truncated"),
                       InputError);
  CHECK_THROWS_WITH_AS(eval::parse_result("bogus 1\nend\n", "c.txt"), doctest::Contains("unknown field 'bogus'"), InputError);
  CHECK_THROWS_WITH_AS(eval::parse_result("cd 1x\nend\n", "c.txt"), doctest::Contains("bad number"), InputError);
  CHECK_THROWS_WITH_AS(eval::parse_result("cd 1\nend\n", "c.txt"), doctest::Contains("missing field"), InputError);
}
