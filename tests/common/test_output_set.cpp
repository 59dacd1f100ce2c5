#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <stdexcept>

#include "common/error.h"
#include "common/file_io.h"
#include "common/output_set.h"
#include "tests/support/snapshot.h"

using namespace pm;
namespace fs = std::filesystem;

namespace {

struct Dir {
  fs::path path;
  Dir() : path(fs::temp_directory_path() / ("pelvimesh_test_output_set_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

std::string text_of(const std::string& path) {
  const Bytes b = read_file(path);
  return std::string(b.begin(), b.end());
}

}  // namespace

TEST_CASE("outputs appear together at commit, and not before") {
  Dir dir;
  const std::string a = dir / "a.stl", b = dir / "b.json";
  OutputSet outputs(Overwrite::refuse, {});
  outputs.file(a, "-o", {".stl", ".obj"});
  outputs.file(b, "--json", {".json"});
  outputs.write(a, std::string("solid"));
  outputs.write(b, std::string("{}"));
  CHECK_FALSE(fs::exists(a));  // staged, hidden, beside the target
  CHECK_FALSE(fs::exists(b));
  const auto staged = test::snapshot(dir.path.string());
  CHECK(staged.size() == 2);
  for (const auto& [name, sum] : staged) CHECK(name[0] == '.');
  outputs.commit();
  CHECK(text_of(a) == "solid");
  CHECK(text_of(b) == "{}");
  CHECK(test::snapshot(dir.path.string()).size() == 2);  // no temporary left
}

TEST_CASE("a run that fails leaves the folder as it found it, created folders included") {
  Dir dir;
  write_file_atomic(dir / "keep.txt", std::string("mine"));
  const auto before = test::snapshot(dir.path.string());
  const std::string deep = dir / "new/deeper";
  try {
    OutputSet outputs(Overwrite::allow, {});
    outputs.directory(deep, "--out-dir");
    CHECK(fs::is_directory(deep));
    outputs.file(deep + "/x.stl", "--out-dir", {".stl"});
    outputs.file(dir / "keep.txt", "--log");  // replaced only at commit
    outputs.write(deep + "/x.stl", std::string("partial"));
    outputs.write(dir / "keep.txt", std::string("replaced"));
    throw std::runtime_error("a later step failed");
  } catch (const std::runtime_error&) {
  }
  CHECK(test::snapshot_diff(before, test::snapshot(dir.path.string())) == "");
  CHECK(text_of(dir / "keep.txt") == "mine");

  // Same without an exception: the set just goes out of scope uncommitted.
  {
    OutputSet outputs(Overwrite::refuse, {});
    outputs.directory(dir / "other", "--out-dir");
    outputs.file(dir / "other/y.obj", "--out-dir");
    outputs.write(dir / "other/y.obj", std::string("v 0 0 0"));
  }
  CHECK(test::snapshot_diff(before, test::snapshot(dir.path.string())) == "");
}

TEST_CASE("conflicts are refused up front: two outputs on one path, an input, an existing file, a wrong extension") {
  Dir dir;
  write_file_atomic(dir / "in.nii.gz", std::string("input"));
  write_file_atomic(dir / "old.stl", std::string("old"));
  fs::create_directories(dir / "sub");
  fs::create_directory_symlink(dir.path / "sub", dir.path / "link");
  const auto before = test::snapshot(dir.path.string());
  {
    OutputSet outputs(Overwrite::refuse, {dir / "in.nii.gz"});
    outputs.file(dir / "x.stl", "-o");
    CHECK_THROWS_WITH_AS(outputs.file(dir / "x.stl", "--json"), doctest::Contains("also the output of -o"), UsageError);
    CHECK_THROWS_AS(outputs.file(dir.path.string() + "/./sub/../x.stl", "--log"), UsageError);
    outputs.file(dir / "sub/y.stl", "-o");
    CHECK_THROWS_AS(outputs.file(dir / "link/y.stl", "--json"), UsageError);  // same file through a symlink
    CHECK_THROWS_WITH_AS(outputs.file(dir / "in.nii.gz", "-o"), doctest::Contains("is also an input"), FileError);
    CHECK_THROWS_WITH_AS(outputs.file(dir / "old.stl", "-o"), doctest::Contains("already exists (use --force"),
                         FileError);
    CHECK_THROWS_WITH_AS(outputs.file(dir / "o.stl", "-o", {".nii", ".nii.gz"}),
                         doctest::Contains("expected a .nii or .nii.gz file"), UsageError);
    outputs.file(dir / "o.NII.GZ", "-o", {".nii", ".nii.gz"});
    CHECK_THROWS_AS(outputs.file(dir / "missing/z.stl", "-o"), FileError);
    CHECK_THROWS_AS(outputs.file(dir / "sub", "-o"), FileError);
    CHECK_THROWS_AS(outputs.file("", "-o"), UsageError);
    CHECK_THROWS_AS(outputs.directory(dir / "old.stl", "--out-dir"), FileError);
    CHECK_THROWS_AS(outputs.directory(dir / "x.stl", "--out-dir"), UsageError);  // also a file output
  }
  CHECK(test::snapshot_diff(before, test::snapshot(dir.path.string())) == "");
  // With overwriting allowed an existing file is replaced, but never an input.
  OutputSet outputs(Overwrite::allow, {dir / "in.nii.gz"});
  CHECK_THROWS_AS(outputs.file(dir / "in.nii.gz", "-o"), FileError);
  outputs.file(dir / "old.stl", "-o");
  outputs.write(dir / "old.stl", std::string("new"));
  outputs.commit();
  CHECK(text_of(dir / "old.stl") == "new");
}

TEST_CASE("writers get a hidden temporary with the target's name at the end; their errors name the target") {
  Dir dir;
  OutputSet outputs(Overwrite::refuse, {});
  const std::string target = dir / "labels.nii.gz";
  outputs.file(target, "-o", {".nii.gz"});
  std::string seen;
  outputs.write_with(target, [&](const std::string& tmp) {
    seen = tmp;
    write_file_atomic(tmp, std::string("z"));
  });
  CHECK(fs::path(seen).parent_path() == fs::path(target).parent_path());
  CHECK(fs::path(seen).filename().string()[0] == '.');
  CHECK(seen.size() > target.size());
  CHECK(seen.compare(seen.size() - 13, 13, "labels.nii.gz") == 0);
  try {
    outputs.write_with(target, [&](const std::string& tmp) { throw FileError(tmp, "disk full"); });
    FAIL("no throw");
  } catch (const FileError& e) {
    CHECK(e.file() == target);
    CHECK(std::string(e.what()) == target + ": disk full");
  }
  CHECK_THROWS_AS(outputs.write(dir / "undeclared.txt", std::string("x")), InternalError);
}

TEST_CASE("commit refuses a declared output that was never written, and a file that appeared meanwhile") {
  Dir dir;
  {
    OutputSet outputs(Overwrite::refuse, {});
    outputs.file(dir / "a.txt", "-o");
    outputs.file(dir / "b.txt", "--log");
    outputs.write(dir / "a.txt", std::string("a"));
    CHECK_THROWS_AS(outputs.commit(), InternalError);
  }
  CHECK(test::snapshot(dir.path.string()).empty());
  {
    OutputSet outputs(Overwrite::refuse, {});
    outputs.file(dir / "first.txt", "-o");
    outputs.file(dir / "second.txt", "--log");
    outputs.write(dir / "first.txt", std::string("ours"));
    outputs.write(dir / "second.txt", std::string("ours"));
    write_file_atomic(dir / "first.txt", std::string("someone else's"));
    CHECK_THROWS_WITH_AS(outputs.commit(), doctest::Contains("appeared while the run was writing"), FileError);
  }
  CHECK(text_of(dir / "first.txt") == "someone else's");
  CHECK(test::snapshot(dir.path.string()).size() == 1);
}

TEST_CASE("discarded files go at commit only, and need overwriting allowed") {
  Dir dir;
  write_file_atomic(dir / "stale.nii.gz", std::string("old"));
  {
    OutputSet refuse(Overwrite::refuse, {});
    CHECK_THROWS_AS(refuse.discard(dir / "stale.nii.gz", "-o"), FileError);
    refuse.discard(dir / "absent.nii.gz", "-o");  // nothing to remove: fine
  }
  {
    OutputSet outputs(Overwrite::allow, {});
    outputs.discard(dir / "stale.nii.gz", "-o");
  }
  CHECK(fs::exists(dir / "stale.nii.gz"));  // not committed
  OutputSet outputs(Overwrite::allow, {});
  outputs.discard(dir / "stale.nii.gz", "-o");
  outputs.commit();
  CHECK_FALSE(fs::exists(dir / "stale.nii.gz"));
}
