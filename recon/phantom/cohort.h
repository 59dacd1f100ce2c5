// A phantom cohort on disk: every subject's label map, true surfaces and parameters, and a
// manifest with a deterministic 75/5/20 train/val/test split (paper §2.7).
//
// Layout of DIR (ID = "P" + zero-padded index, at least 3 digits):
//   DIR/ID/labels.nii.gz        label map (with segmentation noise when noise != none)
//   DIR/ID/labels_clean.nii.gz  the noise-free label map (only when noise != none; removed by
//                               an overwriting run without noise)
//   DIR/ID/bladder.stl, uterus.stl, rectum.stl   true surfaces, binary STL, world mm
//   DIR/ID/params.json          subject_json plus the image grid
//   DIR/cohort.json, DIR/cohort.csv   the manifest (paths relative to DIR)
// Split sizes: largest-remainder rounding of (0.75, 0.05, 0.20) * N, remainder ties going to
// train, then val, then test (N = 100: 75/5/20; N = 7: 5/0/2). Which subjects go where is a
// permutation drawn from the seed (its own stream), so it does not depend on the thread count.
// Existing outputs are refused (FileError) unless overwrite is allow; subjects are generated in
// parallel (pm::parallel_for), each from its own random stream; files are written atomically.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/file_io.h"
#include "common/output_set.h"
#include "common/json.h"
#include "recon/phantom/phantom.h"

namespace pm::phantom {

enum class Split { train, val, test };
const char* split_name(Split split);

std::array<int, 3> split_sizes(int n);
std::vector<Split> assign_splits(int n, std::uint64_t seed);

// "P007" for index 7 of 100; "P0007" for index 7 of 5000.
std::string subject_id(int index, int n);

struct CohortOptions {
  int subjects = 10;
  std::uint64_t seed = 0;
  PhantomOptions phantom;
  Overwrite overwrite = Overwrite::refuse;
  // Called after each subject with (done, total), serialised; may be empty.
  std::function<void(int, int)> progress;
};

// Writes the cohort and returns the manifest (the content of cohort.json): all of it or, when
// anything fails, none of it (common/output_set.h). Throws InputError on subjects < 1, FileError
// on existing outputs (before any work) or unwritable paths.
Json write_cohort(const std::string& dir, const CohortOptions& options);

// The same staged in `outputs` (which decides about existing files; options.overwrite is not
// used), for a caller that commits it together with outputs of its own. With `subjects`, also
// the subjects generated (what the files hold), by index.
Json write_cohort(OutputSet& outputs, const std::string& dir, const CohortOptions& options,
                  std::vector<Subject>* subjects = nullptr);

const char* noise_name(NoiseLevel level);

}  // namespace pm::phantom
