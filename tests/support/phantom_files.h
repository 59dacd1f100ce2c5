// One phantom subject on disk for the tests that run the CLI on files, instead of third-party
// data: `pelvimesh phantom --subjects 1 --seed 0` written once per test process into a temporary
// folder (removed at exit). Labels 1, 2, 3 = bladder, uterus, rectum (recon/phantom/cohort.h).
#pragma once

#include <string>

namespace pm::test {

struct PhantomFiles {
  std::string dir;      // the cohort folder
  std::string labels;   // the sagittal MRI label map (.nii.gz)
  std::string bladder, uterus, rectum;  // the true surfaces (binary STL, world mm)
};

const PhantomFiles& phantom_files();

}  // namespace pm::test
