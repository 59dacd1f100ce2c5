// The fuzz targets in the normal suite: every generated seed is accepted, every kept crasher
// (tests/fuzz/crashers/<target>/) and a few thousand deterministic mutations of the seeds are
// handled without a finding, and the fuzz build runs every target.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "common/rng.h"
#include "tests/fuzz/fuzz_target.h"
#include "tests/fuzz/seeds.h"

namespace fs = std::filesystem;
using pm::Bytes;

namespace {

struct SeedDir {
  fs::path path = fs::temp_directory_path() / ("pelvimesh_test_fuzz_seeds_" + std::to_string(::getpid()));
  SeedDir() {
    fs::remove_all(path);
    count = pm::fuzz::write_seeds(path.string());
  }
  ~SeedDir() { fs::remove_all(path); }
  int count = 0;
};

std::vector<Bytes> files_in(const fs::path& dir) {
  std::vector<fs::path> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file()) names.push_back(e.path());
  std::sort(names.begin(), names.end());
  std::vector<Bytes> out;
  for (const auto& n : names) out.push_back(pm::read_file(n.string()));
  return out;
}

bool run(const pm::fuzz::Target& t, const Bytes& b) { return t.run(b.data(), b.size()); }

}  // namespace

TEST_CASE("fuzz: every target accepts each of its generated seeds") {
  SeedDir seeds;
  CHECK(seeds.count >= 25);
  const auto targets = pm::fuzz::targets();
  CHECK(targets.size() >= 9);
  for (const auto& t : targets) {
    CAPTURE(t.name);
    const auto inputs = files_in(seeds.path / t.name);
    CHECK(inputs.size() >= 2);
    for (const auto& b : inputs) CHECK(run(t, b));
    CHECK_FALSE(run(t, Bytes{}));
  }
}

TEST_CASE("fuzz: kept crashers and mutated seeds give no finding") {
  SeedDir seeds;
  pm::Rng rng(2024);
  for (const auto& t : pm::fuzz::targets()) {
    CAPTURE(t.name);
    for (const auto& b : files_in(fs::path(PELVIMESH_SOURCE_DIR) / "tests/fuzz/crashers" / t.name))
      CHECK_NOTHROW(run(t, b));
    int accepted = 0, refused = 0;
    for (const auto& seed : files_in(seeds.path / t.name))
      for (int trial = 0; trial < 300; ++trial) {
        Bytes b = seed;
        const int edits = 1 + static_cast<int>(rng.below(4));
        for (int e = 0; e < edits && !b.empty(); ++e) {
          const std::size_t at = rng.below(b.size());
          switch (rng.below(4)) {
            case 0: b[at] = static_cast<std::uint8_t>(rng.below(256)); break;       // overwrite
            case 1: b[at] ^= static_cast<std::uint8_t>(1u << rng.below(8)); break;  // flip a bit
            case 2: b.resize(at); break;                                           // truncate
            default: b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(rng.below(256)));
          }
        }
        bool ok = false;
        CHECK_NOTHROW(ok = run(t, b));
        (ok ? accepted : refused)++;
      }
    CHECK(refused > 0);  // the mutations reach the readers' checks
  }
}

TEST_CASE("fuzz: the fuzz build runs every registered target") {
  std::ifstream in(std::string(PELVIMESH_SOURCE_DIR) + "/tests/fuzz/CMakeLists.txt");
  std::stringstream text;
  text << in.rdbuf();
  const std::string cmake = text.str();
  const auto begin = cmake.find("set(fuzz_targets ");
  REQUIRE(begin != std::string::npos);
  std::string list(1, ' ');  // (appended piecewise: g++ 12 warns falsely on " " + substr + " ")
  list.append(cmake, begin + 17, cmake.find(')', begin) - begin - 17).push_back(' ');
  for (const auto& t : pm::fuzz::targets()) {
    CAPTURE(t.name);
    CHECK(list.find(" " + t.name + " ") != std::string::npos);
  }
}
