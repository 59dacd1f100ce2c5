#include <doctest/doctest.h>

#include <cmath>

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
