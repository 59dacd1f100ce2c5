#include "tests/support/phantom_files.h"

#include <unistd.h>

#include <filesystem>

#include "recon/phantom/cohort.h"

namespace pm::test {

namespace {

struct Cohort {
  PhantomFiles files;
  Cohort() {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_phantom_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    phantom::CohortOptions options;
    options.subjects = 1;
    options.seed = 0;
    phantom::write_cohort(dir.string(), options);
    const fs::path subject = dir / phantom::subject_id(0, 1);
    files = {dir.string(), (subject / "labels.nii.gz").string(), (subject / "bladder.stl").string(),
             (subject / "uterus.stl").string(), (subject / "rectum.stl").string()};
  }
  ~Cohort() {
    std::error_code ignored;
    std::filesystem::remove_all(files.dir, ignored);
  }
};

}  // namespace

const PhantomFiles& phantom_files() {
  static const Cohort cohort;
  return cohort.files;
}

}  // namespace pm::test
