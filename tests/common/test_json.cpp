#include <doctest/doctest.h>

#include <cmath>

#include "common/error.h"
#include "common/json.h"

using pm::Json;

TEST_CASE("json: insertion order, escaping, numbers that read back, NaN as null") {
  Json j = Json::object();
  j["b"] = 1;
  j["a"] = "x\"y\n";
  j["c"] = Json::array({true, nullptr, 0.1});
  j["d"] = std::nan("");
  j["b"] = 2;  // replaces in place, keeps position
  CHECK(j.dump() == "{\"b\": 2, \"a\": \"x\\\"y\\n\", \"c\": [true, null, 0.1], \"d\": null}");
  CHECK(Json(1.0 / 3.0).dump() == "0.3333333333333333");
  CHECK(std::stod(Json(1.0 / 3.0).dump()) == 1.0 / 3.0);
  CHECK(Json::object().dump(2) == "{}");
  Json nested = Json::object();
  nested["list"] = Json::array_of(std::vector<int>{1, 2});
  CHECK(nested.dump(2) == "{\n  \"list\": [\n    1,\n    2\n  ]\n}");
  CHECK(Json(std::string(1, '\x01')).dump() == "\"\\u0001\"");
}

TEST_CASE("json reading: a document read back in member order, typed accessors, errors naming the source") {
  Json j = Json::object();
  j["name"] = "P007";
  j["count"] = 3;
  j["ratio"] = 0.25;
  j["ok"] = true;
  j["list"] = Json::array({1, "two", nullptr});
  j["nested"] = Json::object();
  j["nested"]["z"] = 1;
  j["nested"]["a"] = 2;
  const Json r = Json::parse(j.dump(2), "test.json");
  CHECK(r.dump() == j.dump());  // the same members in the same order
  CHECK(r.at("name").as_string() == "P007");
  CHECK(r.at("count").as_int() == 3);
  CHECK(r.at("ratio").as_number() == 0.25);
  CHECK(r.at("ok").as_bool());
  CHECK(r.at("list").elements().size() == 3);
  CHECK(r.at("list").elements()[2].is_null());
  CHECK(r.at("nested").items().front().first == "z");
  CHECK(r.find("absent") == nullptr);
  CHECK(Json::parse("2.0", "x").as_int() == 2);
  CHECK_THROWS_WITH_AS(r.at("absent"), doctest::Contains("missing key 'absent'"), pm::InputError);
  CHECK_THROWS_WITH_AS(r.at("count").as_string(), doctest::Contains("expected a string, got a number"), pm::InputError);
  CHECK_THROWS_AS(r.at("ratio").as_int(), pm::InputError);
  CHECK_THROWS_AS(r.at("name").elements(), pm::InputError);
  CHECK_THROWS_WITH_AS(Json::parse("{\"a\": [1, 2,", "broken.json"), doctest::Contains("broken.json: invalid JSON"),
                       pm::FileError);
  CHECK_THROWS_AS(Json::read("/nonexistent/cohort.json"), pm::FileError);
}

TEST_CASE("json: -0.0 is written so that it reads back as itself (not as the integer 0)") {
  CHECK(Json(-0.0).dump() == "-0.0");
  const Json back = Json::parse(Json(-0.0).dump(), "t");
  CHECK(std::signbit(back.as_number()));
  CHECK(back.dump() == "-0.0");
  CHECK(Json(0.0).dump() == "0");
}
