// Helpers of the NIfTI tests (test_nifti*.cpp): raw headers built byte by byte, temporary
// paths, affine comparisons.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>

#include <Eigen/Geometry>
#include <doctest/doctest.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/limits.h"
#include "common/rng.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "tests/support/shared_data.h"

namespace pm::test::nifti {

using namespace pm::geo;
namespace fs = std::filesystem;

inline std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_nifti_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

inline std::string real_mask(const std::string& name) { return pm::test::shared_data("real/masks/" + name); }

template <class T>
inline void put(Bytes& b, std::size_t offset, T value, bool swap) {
  std::uint8_t raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (swap) std::reverse(raw, raw + sizeof(T));
  std::memcpy(b.data() + offset, raw, sizeof(T));
}

template <class T>
inline Bytes encode(const std::vector<T>& values, bool swap) {
  Bytes out(values.size() * sizeof(T));
  for (std::size_t v = 0; v < values.size(); ++v) put(out, v * sizeof(T), values[v], swap);
  return out;
}

// A header built field by field from nifti1.h / nifti2.h, independently of the reader.
struct RawImage {
  int version = 1;
  bool swap = false;
  std::array<std::int64_t, 8> dim{3, 2, 3, 4, 1, 1, 1, 1};
  int datatype = 2;
  std::array<double, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};
  double vox_offset = -1;  // -1: right after the header (+ 4 extension bytes)
  double slope = 1, inter = 0;
  int qform_code = 0, sform_code = 0;
  std::array<double, 6> quatern{};  // b c d x y z
  std::array<double, 12> srow{};
  std::string magic;  // empty: the single-file magic of the version
  Bytes data;
};

inline Bytes build(const RawImage& im) {
  const bool v2 = im.version == 2;
  const int header = v2 ? 540 : 348;
  const double offset = im.vox_offset < 0 ? header + 4 : im.vox_offset;
  Bytes b(static_cast<std::size_t>(std::max<double>(offset, header)), 0);
  const bool s = im.swap;
  put(b, 0, std::int32_t{header}, s);
  if (v2) {
    const std::string magic = im.magic.empty() ? std::string("n+2\0\r\n\032\n", 8) : im.magic;
    std::memcpy(b.data() + 4, magic.data(), std::min<std::size_t>(8, magic.size()));
    put(b, 12, static_cast<std::int16_t>(im.datatype), s);
    for (int d = 0; d < 8; ++d) put(b, 16 + 8 * d, im.dim[d], s);
    for (int d = 0; d < 8; ++d) put(b, 104 + 8 * d, im.pixdim[d], s);
    put(b, 168, static_cast<std::int64_t>(offset), s);
    put(b, 176, im.slope, s);
    put(b, 184, im.inter, s);
    put(b, 344, std::int32_t{im.qform_code}, s);
    put(b, 348, std::int32_t{im.sform_code}, s);
    for (int q = 0; q < 6; ++q) put(b, 352 + 8 * q, im.quatern[q], s);
    for (int q = 0; q < 12; ++q) put(b, 400 + 8 * q, im.srow[q], s);
  } else {
    const std::string magic = im.magic.empty() ? std::string("n+1\0", 4) : im.magic;
    std::memcpy(b.data() + 344, magic.data(), std::min<std::size_t>(4, magic.size()));
    for (int d = 0; d < 8; ++d) put(b, 40 + 2 * d, static_cast<std::int16_t>(im.dim[d]), s);
    put(b, 70, static_cast<std::int16_t>(im.datatype), s);
    for (int d = 0; d < 8; ++d) put(b, 76 + 4 * d, static_cast<float>(im.pixdim[d]), s);
    put(b, 108, static_cast<float>(offset), s);
    put(b, 112, static_cast<float>(im.slope), s);
    put(b, 116, static_cast<float>(im.inter), s);
    put(b, 252, static_cast<std::int16_t>(im.qform_code), s);
    put(b, 254, static_cast<std::int16_t>(im.sform_code), s);
    for (int q = 0; q < 6; ++q) put(b, 256 + 4 * q, static_cast<float>(im.quatern[q]), s);
    for (int q = 0; q < 12; ++q) put(b, 280 + 4 * q, static_cast<float>(im.srow[q]), s);
  }
  b.insert(b.end(), im.data.begin(), im.data.end());
  return b;
}

inline std::string write_raw(const std::string& name, const Bytes& bytes) {
  const std::string path = temp_path(name);
  write_file_atomic(path, bytes);
  return path;
}

// 24 test values of type T (2 x 3 x 4 voxels), including the type's extremes where they matter.
template <class T>
std::vector<T> sample_values() {
  std::vector<T> v(24);
  for (int i = 0; i < 24; ++i) v[i] = static_cast<T>((i * 7) % 24);
  if constexpr (std::is_signed_v<T>) v[5] = static_cast<T>(-3);
  return v;
}

template <class T>
inline void check_datatype(int code, int version, bool swap) {
  RawImage im;
  im.version = version;
  im.swap = swap;
  im.datatype = code;
  const std::vector<T> values = sample_values<T>();
  im.data = encode(values, swap);
  const std::string path = write_raw("dt_" + std::to_string(code) + "_" + std::to_string(version) + (swap ? "_be" : "_le") + ".nii", build(im));
  const NiftiInfo info = read_nifti_info(path);
  CHECK(info.version == version);
  CHECK(info.byte_swapped == swap);
  CHECK(static_cast<int>(info.datatype) == code);
  const ScalarField f = read_scalar_image(path);
  NiftiInfo with_labels;
  const LabelMap l = read_label_map(path, &with_labels);  // the header from the same read
  CHECK(with_labels.datatype == info.datatype);
  CHECK(with_labels.byte_swapped == info.byte_swapped);
  CHECK(with_labels.voxel_to_world == info.voxel_to_world);
  CHECK(with_labels.dim == info.dim);
  REQUIRE(f.dims == std::array<int, 3>{2, 3, 4});
  REQUIRE(l.dims == f.dims);
  for (int i = 0; i < 24; ++i) {
    CHECK(f.data[i] == static_cast<float>(values[i]));
    CHECK(l.data[i] == static_cast<std::int32_t>(values[i]));
  }
}

inline void check_throws_naming(const std::string& path, const std::string& problem_part) {
  try {
    (void)read_label_map(path);
    FAIL("no error for " << path);
  } catch (const FileError& e) {
    const std::string what = e.what();
    CHECK_MESSAGE(what.find(path) != std::string::npos, what);
    CHECK_MESSAGE(what.find(problem_part) != std::string::npos, what);
    CHECK(e.file() == path);
  }
}

// Each entry rounded to float. A scalar loop: with -march=native (AVX-512) Eigen 3.4's
// A.cast<float>().cast<double>() left some entries unrounded here.
inline Eigen::Matrix4d float_rounded(const Eigen::Matrix4d& A) {
  Eigen::Matrix4d out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out(r, c) = static_cast<double>(static_cast<float>(A(r, c)));
  return out;
}

// Largest entry-wise difference (a scalar loop: g++ 12 warns on Eigen's vectorised 4x4 maxCoeff).
inline double max_abs_diff(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  double m = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(A(r, c) - B(r, c)));
  return m;
}

}  // namespace pm::test::nifti
