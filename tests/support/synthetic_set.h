// Test helper: a small manifest of synthetic organs (ellipsoids of varied shape, two organ kinds)
// as sagittal MRI masks on disk, with their true surfaces, for the training tests.
#pragma once

#include <string>

namespace pm::test {

struct SyntheticSet {
  std::string dir;  // a fresh temporary folder holding the files
  std::string csv;  // dir/cases.csv: mask,label,organ,truth_surface,split
};

// `train` + `val` cases alternating between organ "round" (label 1) and "long" (label 2), one
// label map per case (NIfTI .nii.gz, 5 mm slices along x, 1.5 mm in-plane), seeded shapes.
SyntheticSet synthetic_set(const std::string& name, int train, int val, unsigned seed = 1);

}  // namespace pm::test
