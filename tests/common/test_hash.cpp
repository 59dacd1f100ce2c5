#include <doctest/doctest.h>

#include "common/hash.h"

using namespace pm;

TEST_CASE("Hash64: FNV-1a reference values, length-prefixed strings, stable hex") {
  Hash64 empty;
  CHECK(empty.value() == 0xcbf29ce484222325ULL);  // FNV-1a 64 offset basis
  Hash64 a;
  a.add_raw("a", 1);
  CHECK(a.value() == 0xaf63dc4c8601ec8cULL);  // published FNV-1a 64 of "a"
  CHECK(a.hex() == "af63dc4c8601ec8c");
  Hash64 x, y;
  x.add("ab");
  x.add("c");
  y.add("a");
  y.add("bc");
  CHECK(x.value() != y.value());
  Hash64 d1, d2;
  d1.add(0.0);
  d2.add(-0.0);
  CHECK(d1.value() != d2.value());  // bit patterns, not values
  Hash64 v1, v2;
  v1.add_bytes(std::vector<std::uint8_t>{1, 2, 3});
  v2.add_bytes(std::vector<std::uint8_t>{1, 2, 3});
  CHECK(v1.hex() == v2.hex());
}
