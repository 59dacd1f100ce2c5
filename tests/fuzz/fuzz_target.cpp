#include "tests/fuzz/fuzz_target.h"

#include <algorithm>

#include "common/error.h"

namespace pm::fuzz {

namespace {

std::vector<Target>& registry() {
  static std::vector<Target> list;
  return list;
}

}  // namespace

bool register_target(const char* name, TargetFn fn) {
  registry().push_back({name, fn});
  return true;
}

std::vector<Target> targets() {
  std::vector<Target> list = registry();
  std::sort(list.begin(), list.end(), [](const Target& a, const Target& b) { return a.name < b.name; });
  return list;
}

const Target* find_target(const std::string& name) {
  for (const auto& t : registry())
    if (t.name == name) return &t;
  return nullptr;
}

void require(bool ok, const char* what) {
  if (!ok) throw InternalError(std::string("fuzz check failed: ") + what);
}

}  // namespace pm::fuzz
