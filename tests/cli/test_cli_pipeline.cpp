// info, surface and fit as a user runs them: outputs, JSON, one-line errors, nothing left behind.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "tests/support/run.h"

using pm::test::run_cli;
namespace fs = std::filesystem;

namespace {

struct Dir {
  fs::path path;
  Dir() : path(fs::temp_directory_path() / ("pelvimesh_test_cli_pipeline_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_CASE("info on a NIfTI mask and on a mesh") {
  Dir dir;
  const std::string mask = std::string(PELVIMESH_DATA_DIR) + "/amos_0013_ct_bladder.nii.gz";
  auto r = run_cli("info " + mask + " --json " + (dir / "info.json"));
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("512 x 512 x 82") != std::string::npos);
  CHECK(r.out.find("LAS") != std::string::npos);
  CHECK(r.out.find("31843 voxels") != std::string::npos);
  CHECK(fs::exists(dir / "info.json"));
  auto m = run_cli("info " + std::string(PELVIMESH_DATA_DIR) + "/hra_male_bladder.stl");
  CHECK(m.exit_code == 0);
  CHECK(m.out.find("genus 0") != std::string::npos);
  CHECK(m.out.find("FE-ready") != std::string::npos);
  auto bad = run_cli("info " + (dir / "missing.nii.gz"));
  CHECK(bad.exit_code == 1);
  CHECK(lines(bad.err) == 1);
  CHECK(bad.err.find("missing.nii.gz") != std::string::npos);
}

TEST_CASE("surface writes an FE-ready mesh; bad input exits 1 with one line and writes nothing") {
  Dir dir;
  const std::string mask = std::string(PELVIMESH_DATA_DIR) + "/msd_prostate_mri_whole.nii.gz";
  auto ok = run_cli("surface " + mask + " --smooth taubin -o " + (dir / "p.stl") + " --json " + (dir / "p.json"));
  CHECK(ok.exit_code == 0);
  CHECK(ok.out.find("FE-ready") != std::string::npos);
  CHECK(fs::exists(dir / "p.stl"));
  // The output exists now: refused without --force, replaced with it.
  CHECK(run_cli("surface " + mask + " -o " + (dir / "p.stl")).exit_code == 1);
  CHECK(run_cli("surface " + mask + " -o " + (dir / "p.stl") + " --force").exit_code == 0);
  auto absent = run_cli("surface " + mask + " --label 7 -o " + (dir / "q.stl"));
  CHECK(absent.exit_code == 1);
  CHECK(lines(absent.err) == 1);
  CHECK(absent.err.find("label 7 is absent") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "q.stl"));
  auto usage = run_cli("surface " + mask + " --smooth wobble -o " + (dir / "q.stl"));
  CHECK(usage.exit_code == 2);
  // A corrupt file.
  {
    std::FILE* f = std::fopen((dir / "bad.nii.gz").c_str(), "wb");
    std::fputs("not a nifti file at all", f);
    std::fclose(f);
  }
  auto corrupt = run_cli("surface " + (dir / "bad.nii.gz") + " -o " + (dir / "q.stl"));
  CHECK(corrupt.exit_code == 1);
  CHECK(lines(corrupt.err) == 1);
  CHECK_FALSE(fs::exists(dir / "q.stl"));
  // An output may never replace an input, even with --force.
  auto self = run_cli("surface " + mask + " -o " + mask + " --force");
  CHECK(self.exit_code == 1);
  CHECK(self.err.find("is also an input") != std::string::npos);
}

TEST_CASE("fit: usage errors and a short run with its convergence log") {
  Dir dir;
  const std::string mask = std::string(PELVIMESH_DATA_DIR) + "/msd_prostate_mri_whole.nii.gz";
  CHECK(run_cli("fit " + mask + " --label 1").exit_code == 2);  // no output given
  CHECK(run_cli("fit " + mask + " --label 1 --labels a=1 -o x.stl").exit_code == 2);
  auto r = run_cli("fit " + mask + " --label 1 --iterations 60 --template-level 3 -o " + (dir / "fit.stl") + " --log " +
                   (dir / "log.csv") + " --log-every 20 --json " + (dir / "fit.json"));
  CHECK(r.exit_code == 0);
  CHECK(fs::exists(dir / "fit.stl"));
  CHECK(fs::exists(dir / "log.csv"));
  CHECK(fs::exists(dir / "fit.json"));
}
