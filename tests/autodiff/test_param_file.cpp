#include <doctest/doctest.h>

#include <filesystem>

#include <unistd.h>

#include "autodiff/param_file.h"
#include "common/error.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& n) const { return (path / n).string(); }
};

}  // namespace

TEST_CASE("parameter files round-trip bit-exactly with metadata") {
  TempDir dir("pelvimesh_test_params");
  Rng rng(61);
  ad::Parameter<float> w("layer1.weight", random_matrix(7, 5, rng).cast<float>());
  ad::Parameter<float> b("layer1.bias", random_matrix(1, 5, rng).cast<float>());
  ad::Parameter<float> e("empty", ad::Matrix<float>(0, 4));
  const std::string path = dir.file("model.pmp");
  ad::save_parameters<float>(path, {&w, &b, &e}, "{\"arch\":\"mlp\"}");
  ad::Parameter<float> w2("layer1.weight", ad::Matrix<float>::Zero(7, 5));
  ad::Parameter<float> b2("layer1.bias", ad::Matrix<float>::Zero(1, 5));
  ad::Parameter<float> e2("empty", ad::Matrix<float>(0, 4));
  CHECK(ad::load_parameters<float>(path, {&b2, &e2, &w2}) == "{\"arch\":\"mlp\"}");
  CHECK(w2.value == w.value);
  CHECK(b2.value == b.value);
  ad::Parameter<double> wd("w", random_matrix(3, 3, rng));
  ad::save_parameters<double>(dir.file("d.pmp"), {&wd});
  ad::Parameter<double> wd2("w", Md::Zero(3, 3));
  ad::load_parameters<double>(dir.file("d.pmp"), {&wd2});
  CHECK(wd2.value == wd.value);
}

TEST_CASE("truncated, corrupted and mismatching parameter files fail with a clear message") {
  TempDir dir("pelvimesh_test_params_bad");
  Rng rng(62);
  ad::Parameter<float> w("w", random_matrix(4, 3, rng).cast<float>());
  const std::string path = dir.file("m.pmp");
  ad::save_parameters<float>(path, {&w});
  const Bytes good = read_file(path);
  ad::Parameter<float> target("w", ad::Matrix<float>::Zero(4, 3));

  for (std::size_t cut = 0; cut < good.size(); ++cut) {
    write_file_atomic(dir.file("cut.pmp"), Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(cut)));
    CHECK_THROWS_AS(ad::load_parameters<float>(dir.file("cut.pmp"), {&target}), FileError);
  }
  for (std::size_t at = 0; at < good.size(); at += 3) {
    Bytes bad = good;
    bad[at] ^= 0x40;
    write_file_atomic(dir.file("flip.pmp"), bad);
    CHECK_THROWS_AS(ad::load_parameters<float>(dir.file("flip.pmp"), {&target}), FileError);
  }
  CHECK(target.value.isZero());  // nothing was modified by the failed loads

  ad::Parameter<float> wrong_shape("w", ad::Matrix<float>::Zero(3, 4));
  CHECK_THROWS_WITH_AS(ad::load_parameters<float>(path, {&wrong_shape}),
                       (path + ": parameter 'w' has shape 4x3, expected 3x4").c_str(), FileError);
  ad::Parameter<float> other("v", ad::Matrix<float>::Zero(4, 3));
  CHECK_THROWS_WITH_AS(ad::load_parameters<float>(path, {&other}), (path + ": missing parameter 'v'").c_str(), FileError);
  CHECK_THROWS_WITH_AS(ad::load_parameters<float>(path, {}), doctest::Contains("unexpected parameter 'w'"), FileError);
  write_file_atomic(dir.file("text.pmp"), std::string("hello, this is not a model file at all"));
  CHECK_THROWS_WITH_AS(ad::load_parameters<float>(dir.file("text.pmp"), {&target}), doctest::Contains("bad magic"),
                       FileError);
  CHECK_THROWS_AS(ad::save_parameters<float>(dir.file("dup.pmp"), {&w, &w}), InputError);
}
