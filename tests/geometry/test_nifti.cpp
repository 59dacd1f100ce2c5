#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/file_io.h"
#include "common/limits.h"
#include "common/rng.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;
namespace fs = std::filesystem;

namespace {

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_nifti_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

std::string real_mask(const std::string& name) { return pm::test::shared_data("real/masks/" + name); }

template <class T>
void put(Bytes& b, std::size_t offset, T value, bool swap) {
  std::uint8_t raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (swap) std::reverse(raw, raw + sizeof(T));
  std::memcpy(b.data() + offset, raw, sizeof(T));
}

template <class T>
Bytes encode(const std::vector<T>& values, bool swap) {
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

Bytes build(const RawImage& im) {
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

std::string write_raw(const std::string& name, const Bytes& bytes) {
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
void check_datatype(int code, int version, bool swap) {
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

void check_throws_naming(const std::string& path, const std::string& problem_part) {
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
Eigen::Matrix4d float_rounded(const Eigen::Matrix4d& A) {
  Eigen::Matrix4d out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out(r, c) = static_cast<double>(static_cast<float>(A(r, c)));
  return out;
}

// Largest entry-wise difference (a scalar loop: g++ 12 warns on Eigen's vectorised 4x4 maxCoeff).
double max_abs_diff(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  double m = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(A(r, c) - B(r, c)));
  return m;
}

}  // namespace

TEST_CASE("nifti: every datatype, both versions and byte orders, reads the stored values") {
  for (int version : {1, 2})
    for (bool swap : {false, true}) {
      CAPTURE(version);
      CAPTURE(swap);
      check_datatype<std::uint8_t>(2, version, swap);
      check_datatype<std::int16_t>(4, version, swap);
      check_datatype<std::int32_t>(8, version, swap);
      check_datatype<float>(16, version, swap);
      check_datatype<double>(64, version, swap);
      check_datatype<std::int8_t>(256, version, swap);
      check_datatype<std::uint16_t>(512, version, swap);
      check_datatype<std::uint32_t>(768, version, swap);
      check_datatype<std::int64_t>(1024, version, swap);
      check_datatype<std::uint64_t>(1280, version, swap);
    }
}

TEST_CASE("nifti: label maps round trip for each written datatype, .nii and .nii.gz") {
  // An oblique affine with a negative determinant (qfac = -1), entries exact in float.
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() *
                            Eigen::Vector3d(0.7, 0.8, -5.0).asDiagonal();
  A.block<3, 1>(0, 3) = Eigen::Vector3d(-120.5, 33.25, 7.0);
  A = float_rounded(A);
  struct Case {
    LabelDatatype type;
    int max_label, min_label;
    NiftiDatatype expected;
  };
  const Case cases[] = {{LabelDatatype::smallest, 255, 0, NiftiDatatype::uint8},
                        {LabelDatatype::smallest, 300, -2, NiftiDatatype::int16},
                        {LabelDatatype::smallest, 70000, 0, NiftiDatatype::int32},
                        {LabelDatatype::uint8, 7, 0, NiftiDatatype::uint8},
                        {LabelDatatype::int16, 7, -7, NiftiDatatype::int16},
                        {LabelDatatype::int32, 7, 0, NiftiDatatype::int32}};
  for (const Case& c : cases)
    for (const std::string ext : {".nii", ".nii.gz"}) {
      LabelMap labels({5, 4, 3}, A, 0);
      for (std::size_t v = 0; v < labels.size(); ++v) labels.data[v] = static_cast<std::int32_t>((v * 13) % 5);
      labels.data[7] = c.max_label;
      labels.data[11] = c.min_label;
      const std::string path = temp_path("labels_" + std::to_string(static_cast<int>(c.expected)) + ext);
      NiftiWriteOptions options;
      options.datatype = c.type;
      write_label_map(path, labels, options);
      CHECK(is_gzip(read_file(path)) == (ext == ".nii.gz"));
      const NiftiInfo info = read_nifti_info(path);
      CHECK(info.datatype == c.expected);
      CHECK(info.sform_code == 1);
      CHECK(info.qform_code == 1);
      CHECK(info.affine_source == AffineSource::sform);
      CHECK(info.orientation == orientation_code(A));
      CHECK(max_abs_diff(info.qform, A) < 1e-4);  // float quaternion, no shear
      const LabelMap back = read_label_map(path);
      CHECK(back.dims == labels.dims);
      CHECK(back.voxel_to_world == A);
      CHECK(back.data == labels.data);
    }
}

TEST_CASE("nifti: labels that do not fit the requested datatype are refused") {
  LabelMap labels({2, 2, 2}, Eigen::Matrix4d::Identity(), 0);
  labels.data[3] = 256;
  NiftiWriteOptions options;
  options.datatype = LabelDatatype::uint8;
  CHECK_THROWS_AS(write_label_map(temp_path("no.nii"), labels, options), InputError);
  labels.data[3] = -40000;
  options.datatype = LabelDatatype::int16;
  CHECK_THROWS_AS(write_label_map(temp_path("no.nii"), labels, options), InputError);
  CHECK_THROWS_AS(write_label_map(temp_path("no.nii"), LabelMap({40000, 1, 1}, Eigen::Matrix4d::Identity()), {}), InputError);
}

TEST_CASE("nifti: scalar images round trip as float32") {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.diagonal() << -0.75, -0.5, 4.0, 1.0;
  ScalarField f({3, 4, 5}, A, 0.0f);
  for (std::size_t v = 0; v < f.size(); ++v) f.data[v] = static_cast<float>(v) * 0.37f - 9.0f;
  for (const std::string ext : {".nii", ".nii.gz"}) {
    const std::string path = temp_path("scalar" + ext);
    write_scalar_image(path, f);
    const ScalarField back = read_scalar_image(path);
    CHECK(back.voxel_to_world == A);
    CHECK(back.data == f.data);
    CHECK(read_nifti_info(path).orientation == "LPS");
    CHECK_THROWS_WITH_AS(read_label_map(path), doctest::Contains("not a label map"), FileError);
  }
}

TEST_CASE("nifti: sform beats qform beats pixdim") {
  RawImage im;
  im.data = encode(sample_values<std::uint8_t>(), false);
  im.pixdim = {-1, 0.5, 0.75, 3.0, 1, 1, 1, 1};  // qfac -1
  // qform: 90 degrees about z, quaternion (a, b, c, d) = (cos 45, 0, 0, sin 45).
  im.quatern = {0, 0, std::sqrt(0.5), 10, 20, 30};
  im.srow = {2, 0, 0, 1, 0, 3, 0, 2, 0, 0, 4, 3};
  Eigen::Matrix4d sform = Eigen::Matrix4d::Identity();
  sform.topRows<3>() << 2, 0, 0, 1, 0, 3, 0, 2, 0, 0, 4, 3;
  Eigen::Matrix4d qform = Eigen::Matrix4d::Identity();
  // R = [[0,-1,0],[1,0,0],[0,0,1]] times diag(0.5, 0.75, -3).
  qform.topRows<3>() << 0, -0.75, 0, 10, 0.5, 0, 0, 20, 0, 0, -3, 30;
  Eigen::Matrix4d pixdim = Eigen::Matrix4d::Identity();
  pixdim.diagonal() << 0.5, 0.75, 3.0, 1.0;

  im.sform_code = 2, im.qform_code = 1;
  NiftiInfo info = read_nifti_info(write_raw("both.nii", build(im)));
  CHECK(info.affine_source == AffineSource::sform);
  CHECK(max_abs_diff(info.voxel_to_world, sform) < 1e-12);
  CHECK(max_abs_diff(info.qform, qform) < 1e-6);

  im.sform_code = 0;
  info = read_nifti_info(write_raw("qonly.nii", build(im)));
  CHECK(info.affine_source == AffineSource::qform);
  CHECK(max_abs_diff(info.voxel_to_world, qform) < 1e-6);
  CHECK(read_label_map(write_raw("qonly.nii", build(im))).voxel_to_world == info.voxel_to_world);

  im.qform_code = 0;
  info = read_nifti_info(write_raw("pixonly.nii", build(im)));
  CHECK(info.affine_source == AffineSource::pixdim);
  CHECK(max_abs_diff(info.voxel_to_world, pixdim) < 1e-7);
  CHECK(info.orientation == "RAS");
}

TEST_CASE("nifti: quaternion <-> affine, any rotation, both determinant signs") {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    if (trial % 10 == 0) q = Eigen::Quaterniond(0, rng.normal(), rng.normal(), rng.normal());  // 180 degrees
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d zoom(rng.uniform(0.3, 5), rng.uniform(0.3, 5), rng.uniform(0.3, 5));
    const Eigen::Vector3d offset(rng.normal(0, 100), rng.normal(0, 100), rng.normal(0, 100));
    const double qfac = trial % 2 ? -1.0 : 1.0;
    const Eigen::Matrix4d A = quatern_to_affine(q.vec(), offset, zoom, qfac);
    Eigen::Matrix4d expected = Eigen::Matrix4d::Identity();
    expected.topLeftCorner<3, 3>() = q.toRotationMatrix() * Eigen::Vector3d(zoom[0], zoom[1], qfac * zoom[2]).asDiagonal();
    expected.block<3, 1>(0, 3) = offset;
    CHECK(max_abs_diff(A, expected) < 1e-9);
    const Quatern back = affine_to_quatern(A);
    CHECK(back.qfac == qfac);
    CHECK((back.pixdim - zoom).norm() < 1e-9);
    CHECK(max_abs_diff(quatern_to_affine(back.bcd, back.offset, back.pixdim, back.qfac), A) < 1e-9);
  }
}

TEST_CASE("nifti: orientation codes") {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  CHECK(orientation_code(A) == "RAS");
  A.diagonal() << -1, -1, 1, 1;
  CHECK(orientation_code(A) == "LPS");
  // Sagittal slices: i runs posterior->anterior? Here i -> +y (A), j -> -z (I), k -> -x (L).
  A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() << 0, 0, -5, 0.7, 0, 0, 0, -0.7, 0;
  CHECK(orientation_code(A) == "AIL");
  // Slightly oblique still picks the dominant axis.
  A = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  CHECK(orientation_code(A) == "RAS");
}

TEST_CASE("nifti: scl_slope / scl_inter") {
  RawImage im;
  im.datatype = 4;
  im.data = encode(sample_values<std::int16_t>(), false);
  im.slope = 2, im.inter = 1;
  const std::string path = write_raw("scaled.nii", build(im));
  const ScalarField f = read_scalar_image(path);
  const LabelMap l = read_label_map(path);
  const auto values = sample_values<std::int16_t>();
  for (int i = 0; i < 24; ++i) {
    CHECK(f.data[i] == 2.0f * values[i] + 1.0f);
    CHECK(l.data[i] == 2 * values[i] + 1);
  }
  im.slope = 0, im.inter = 5;  // slope 0 means "no scaling"
  CHECK(read_scalar_image(write_raw("slope0.nii", build(im))).data[1] == values[1]);
  im.slope = 0.5, im.inter = 0;
  check_throws_naming(write_raw("halves.nii", build(im)), "not a label map");
  // float64 beyond the float range saturates instead of overflowing.
  RawImage wide;
  wide.datatype = 64;
  std::vector<double> huge(24, 1e300);
  huge[1] = -1e300;
  wide.data = encode(huge, false);
  const ScalarField h = read_scalar_image(write_raw("huge64.nii", build(wide)));
  CHECK(h.data[0] == std::numeric_limits<float>::infinity());
  CHECK(h.data[1] == -std::numeric_limits<float>::infinity());
  check_throws_naming(write_raw("huge64.nii", build(wide)), "int32 range");
}

TEST_CASE("nifti: bad files throw FileError naming the file") {
  RawImage good;
  good.data = encode(sample_values<std::uint8_t>(), false);
  auto variant = [&](const std::string& name, auto&& change) {
    RawImage im = good;
    change(im);
    return write_raw(name, build(im));
  };
  check_throws_naming(write_raw("empty.nii", Bytes{}), "too short");
  check_throws_naming(write_raw("text.nii", Bytes{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'}), "not a NIfTI file");
  check_throws_naming(variant("pair.nii", [](RawImage& im) { im.magic = std::string("ni1\0", 4); }), ".hdr/.img");
  check_throws_naming(variant("magic.nii", [](RawImage& im) { im.magic = "abcd"; }), "magic");
  check_throws_naming(variant("magic2.nii", [](RawImage& im) { im.version = 2, im.magic = std::string("n+1\0", 4); }), "magic");
  check_throws_naming(variant("dim0.nii", [](RawImage& im) { im.dim[0] = 0; }), "dim[0]");
  check_throws_naming(variant("dim8.nii", [](RawImage& im) { im.dim[0] = 8; }), "dim[0]");
  check_throws_naming(variant("dimneg.nii", [](RawImage& im) { im.dim[2] = -3; }), "dim[2]");
  check_throws_naming(variant("dimzero.nii", [](RawImage& im) { im.dim[3] = 0; }), "dim[3]");
  check_throws_naming(variant("twod.nii", [](RawImage& im) { im.dim[0] = 2; }), "expected 3-D");
  check_throws_naming(variant("fourd.nii", [](RawImage& im) { im.dim[0] = 4, im.dim[4] = 2; }), "4-D image, expected 3-D");
  check_throws_naming(variant("huge.nii", [](RawImage& im) { im.dim = {3, 32767, 32767, 32767, 1, 1, 1, 1}; }), "too large");
  check_throws_naming(variant("huge2.nii", [](RawImage& im) {
    im.version = 2, im.dim = {3, std::int64_t{1} << 40, std::int64_t{1} << 40, std::int64_t{1} << 40, 1, 1, 1, 1};
  }), "too large");
  check_throws_naming(variant("long2.nii", [](RawImage& im) { im.version = 2, im.dim = {3, std::int64_t{1} << 31, 1, 1, 1, 1, 1, 1}; }),
                      "too large");
  check_throws_naming(variant("complex.nii", [](RawImage& im) { im.datatype = 32; }), "unsupported datatype 32");
  check_throws_naming(variant("rgb.nii", [](RawImage& im) { im.datatype = 128; }), "unsupported datatype 128");
  RawImage far = good;
  far.vox_offset = 1e6;
  Bytes far_bytes = build(far);
  far_bytes.resize(400);
  check_throws_naming(write_raw("offset.nii", far_bytes), "past the end");
  check_throws_naming(variant("offset_small.nii", [](RawImage& im) { im.vox_offset = 100; }), "vox_offset");
  check_throws_naming(variant("short.nii", [](RawImage& im) { im.data.resize(23); }), "data too short");
  check_throws_naming(variant("short16.nii", [](RawImage& im) { im.datatype = 4; }), "data too short");
  check_throws_naming(variant("singular.nii", [](RawImage& im) { im.sform_code = 1; }), "singular");
  check_throws_naming(variant("big_label.nii", [](RawImage& im) {
    im.datatype = 768;
    std::vector<std::uint32_t> v(24, 1);
    v[3] = 3000000000u;
    im.data = encode(v, false);
  }), "int32 range");
  check_throws_naming(variant("nan.nii", [](RawImage& im) {
    im.datatype = 16;
    std::vector<float> v(24, 1.0f);
    v[3] = std::nanf("");
    im.data = encode(v, false);
  }), "not a label map");
  // A 4-D file with a single volume is a 3-D image.
  const LabelMap one = read_label_map(variant("fourd1.nii", [](RawImage& im) { im.dim[0] = 4, im.dim[4] = 1; }));
  CHECK(one.dims == std::array<int, 3>{2, 3, 4});

  Bytes z = gzip(build(good));
  const std::string half = write_raw("half.nii.gz", Bytes(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2)));
  check_throws_naming(half, "gzip");
  z[z.size() / 2] ^= 0xff, z[z.size() / 2 + 1] ^= 0x5a, z[z.size() - 6] ^= 0x11;
  check_throws_naming(write_raw("corrupt.nii.gz", z), "gzip");
  // The name does not decide: a gzip named .nii and a plain file named .nii.gz both read.
  CHECK(read_label_map(write_raw("zipped.nii", gzip(build(good)))).data.size() == 24);
  CHECK(read_label_map(write_raw("plain.nii.gz", build(good))).data.size() == 24);
  CHECK_THROWS_AS(read_label_map(temp_path("does_not_exist.nii")), FileError);
}

TEST_CASE("nifti: files truncated anywhere throw FileError, never crash") {
  for (int version : {1, 2})
    for (bool swap : {false, true}) {
      RawImage im;
      im.version = version, im.swap = swap, im.datatype = 4, im.qform_code = 1, im.quatern = {0.1, 0.2, 0.3, 1, 2, 3};
      im.data = encode(sample_values<std::int16_t>(), swap);
      const Bytes full = build(im);
      CHECK(read_label_map(write_raw("full.nii", full)).data.size() == 24);
      for (std::size_t n = 0; n < full.size(); n += 37) {
        CAPTURE(n);
        const std::string path = write_raw("cut.nii", Bytes(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n)));
        if (n < (version == 1 ? 348u : 540u)) CHECK_THROWS_AS(read_nifti_info(path), FileError);
        else CHECK_NOTHROW(read_nifti_info(path));  // the header alone is read
        CHECK_THROWS_AS(read_label_map(path), FileError);
        CHECK_THROWS_AS(read_label_stats(path), FileError);
      }
    }
}

TEST_CASE("nifti: random header corruption gives a volume or a FileError, nothing else") {
  Rng rng(11);
  for (int version : {1, 2}) {
    RawImage im;
    im.version = version, im.datatype = 4, im.qform_code = 1, im.sform_code = 1;
    im.quatern = {0.1, 0.2, 0.3, 1, 2, 3};
    im.srow = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    im.data = encode(sample_values<std::int16_t>(), false);
    const Bytes full = build(im);
    const std::size_t header = version == 1 ? 348 : 540;
    int read = 0, refused = 0;
    for (int trial = 0; trial < 1500; ++trial) {
      Bytes b = full;
      const int flips = 1 + static_cast<int>(rng.below(4));
      for (int f = 0; f < flips; ++f) b[rng.below(header)] = static_cast<std::uint8_t>(rng.below(256));
      const std::string path = write_raw("fuzz.nii", b);
      try {
        const ScalarField f = read_scalar_image(path);
        CHECK(f.data.size() == static_cast<std::size_t>(f.dims[0]) * f.dims[1] * f.dims[2]);
        ++read;
      } catch (const InputError& e) {  // a FileError, or a LimitError for a huge declared size
        CHECK(std::string(e.what()).find(path) == 0);
        ++refused;
      }
    }
    CHECK(read > 0);
    CHECK(refused > 0);
  }
}

// Reference values: nibabel 5.0.0 (img.affine, img.shape, numpy.unique counts), computed once.
TEST_CASE("nifti: the real AMOS label map (CT, LAS, qform only)" * pm::test::needs_shared_data()) {
  const std::string path = real_mask("amos_0013_ct_labels.nii.gz");
  const NiftiInfo info = read_nifti_info(path);
  CHECK(info.version == 1);
  CHECK(info.gzipped);
  CHECK(info.datatype == NiftiDatatype::uint16);
  CHECK(info.sform_code == 0);
  CHECK(info.qform_code == 1);
  CHECK(info.affine_source == AffineSource::qform);
  CHECK(info.orientation == "LAS");
  Eigen::Matrix4d nibabel = Eigen::Matrix4d::Identity();
  nibabel.topRows<3>() << -0.7810000181, 0, 0, 199.6092987061, 0, 0.7810000181, 0, -199.4817047119, 0, 0, 5, 1345.5;
  CHECK(max_abs_diff(info.voxel_to_world, nibabel) < 1e-8);
  const LabelMap labels = read_label_map(path);
  CHECK(labels.dims == std::array<int, 3>{512, 512, 82});
  CHECK(labels.voxel_to_world == info.voxel_to_world);
  std::map<int, std::int64_t> counts;
  for (const std::int32_t l : labels.data) ++counts[l];
  const std::map<int, std::int64_t> expected{{0, 20707006}, {1, 94546}, {2, 30553}, {3, 40287}, {4, 6753},
                                              {5, 1843}, {6, 373508}, {7, 115022}, {8, 20596}, {9, 19742},
                                              {10, 13921}, {11, 1222}, {12, 1158}, {13, 11078}, {14, 31843},
                                              {15, 26730}};
  CHECK(counts == expected);
  const LabelMap bladder = read_label_map(real_mask("amos_0013_ct_bladder.nii.gz"));
  CHECK(bladder.voxel_to_world == labels.voxel_to_world);
  std::int64_t mismatches = 0;
  for (std::size_t v = 0; v < labels.size(); ++v) mismatches += (labels.data[v] == 14) != (bladder.data[v] == 1);
  CHECK(mismatches == 0);
}

TEST_CASE("nifti: the real MSD prostate masks (MRI, RAS, oblique sform)" * pm::test::needs_shared_data()) {
  const std::string path = real_mask("msd_prostate_mri_zones.nii.gz");
  const NiftiInfo info = read_nifti_info(path);
  CHECK(info.sform_code == 1);
  CHECK(info.qform_code == 1);
  CHECK(info.affine_source == AffineSource::sform);
  CHECK(info.orientation == "RAS");
  Eigen::Matrix4d sform = Eigen::Matrix4d::Identity(), qform = Eigen::Matrix4d::Identity();
  sform.topRows<3>() << 0.6000000238, 0, -0.0000000001, -98.1661071777, 0, 0.5743920803, 1.1561278105, -105.4666748047,
      0, -0.1734191924, 3.8292798996, -39.1753807068;
  qform.topRows<3>() << 0.6000000238, 0, -0.0000000001, -98.1661071777, 0, 0.5743920642, 1.1561277279, -105.4666748047,
      0, -0.1734191868, 3.8292798194, -39.1753807068;
  CHECK(max_abs_diff(info.voxel_to_world, sform) < 1e-8);
  CHECK(max_abs_diff(info.qform, qform) < 1e-8);
  const LabelMap zones = read_label_map(path);
  CHECK(zones.dims == std::array<int, 3>{320, 320, 15});
  std::map<int, std::int64_t> counts;
  for (const std::int32_t l : zones.data) ++counts[l];
  CHECK(counts == std::map<int, std::int64_t>{{0, 1503154}, {1, 5813}, {2, 27033}});
  CHECK(read_nifti_info(real_mask("msd_prostate_mri_whole.nii.gz")).orientation == "RAS");
}

TEST_CASE("nifti: a written real mask reads back identical" * pm::test::needs_shared_data()) {
  const LabelMap zones = read_label_map(real_mask("msd_prostate_mri_zones.nii.gz"));
  const std::string path = temp_path("zones_copy.nii.gz");
  write_label_map(path, zones);
  const LabelMap back = read_label_map(path);
  CHECK(back.data == zones.data);
  CHECK(back.voxel_to_world == float_rounded(zones.voxel_to_world));
  // The sform read from disk is already float, so nothing moved.
  CHECK(back.voxel_to_world == zones.voxel_to_world);
  const NiftiInfo info = read_nifti_info(path);
  CHECK(max_abs_diff(info.qform, zones.voxel_to_world) < 1e-4);
}

TEST_CASE("nifti: a header declaring more than the limit is refused before anything is read") {
  RawImage im;
  im.dim = {3, 1024, 1024, 1024, 1, 1, 1, 1};  // 2 GiB of int16 declared, 48 bytes present
  im.datatype = 4;
  im.data = encode(sample_values<std::int16_t>(), false);
  const std::string path = write_raw("declared_2gib.nii", build(im));
  for (auto read : {+[](const std::string& p) { (void)read_label_map(p); },
                    +[](const std::string& p) { (void)read_label_stats(p); },
                    +[](const std::string& p) { (void)read_nifti_info(p); },
                    +[](const std::string& p) { (void)read_scalar_image(p); }}) {
    try {
      read(path);
      FAIL("no LimitError");
    } catch (const LimitError& e) {
      CHECK(e.limit() == "max-image-mb");
      CHECK(std::string(e.what()) == path + ": the header declares 2048 MiB (vox_offset 352 + 1024 x 1024 x 1024 "
                                            "voxels of 2 bytes), above the limit of 1024 MiB");
    }
  }
  // Raised, the header passes and the data turn out short.
  NiftiReadOptions wide;
  wide.max_bytes = std::uint64_t{8} << 30;
  CHECK_NOTHROW(read_nifti_info(path, wide));
  CHECK_THROWS_WITH_AS(read_label_map(path, nullptr, wide), doctest::Contains("data too short"), FileError);
  // The limit counts the header and extensions too.
  RawImage small;
  small.data = encode(sample_values<std::uint8_t>(), false);
  NiftiReadOptions tight;
  tight.max_bytes = 352 + 24;
  const std::string ok = write_raw("small.nii", build(small));
  CHECK(read_label_map(ok, nullptr, tight).data.size() == 24);
  tight.max_bytes = 352 + 23;
  CHECK_THROWS_AS(read_label_map(ok, nullptr, tight), LimitError);
}

TEST_CASE("nifti: data past the voxels is not read (a gzip bomb costs the declared size)") {
  RawImage im;
  im.data = encode(sample_values<std::uint8_t>(), false);
  const Bytes image = build(im);
  // The image, then 64 MiB of zeros as 64 more gzip members (~64 KiB on disk).
  Bytes bomb = gzip(image);
  const Bytes zeros = gzip(Bytes(std::size_t{1} << 20, 0), 9);
  for (int m = 0; m < 64; ++m) bomb.insert(bomb.end(), zeros.begin(), zeros.end());
  const std::string path = write_raw("bomb.nii.gz", bomb);
  NiftiInfo info;
  const LabelMap labels = read_label_map(path, &info);
  CHECK(labels.data.size() == 24);
  CHECK(info.trailing_data);
  CHECK(info.gzipped);
  NiftiInfo plain;
  (void)read_label_map(write_raw("plain.nii", image), &plain);
  CHECK_FALSE(plain.trailing_data);
  Bytes padded = image;
  padded.resize(padded.size() + 1000, 7);
  NiftiInfo tail;
  CHECK(read_label_map(write_raw("padded.nii", padded), &tail).data == labels.data);
  CHECK(tail.trailing_data);
}

TEST_CASE("nifti: read_label_stats counts what label_stats(read_label_map) counts, without the label map") {
  auto same = [](const std::string& path) {
    NiftiInfo a, b;
    const auto direct = read_label_stats(path, &a);
    REQUIRE(direct.has_value());
    const auto reference = label_stats(read_label_map(path, &b));
    REQUIRE(direct->size() == reference.size());
    for (std::size_t k = 0; k < reference.size(); ++k) {
      CHECK((*direct)[k].label == reference[k].label);
      CHECK((*direct)[k].voxels == reference[k].voxels);
      CHECK((*direct)[k].volume_ml == doctest::Approx(reference[k].volume_ml).epsilon(1e-12));
    }
    CHECK(a.voxel_to_world == b.voxel_to_world);
    // The same from memory.
    const Bytes file = read_file(path);
    const auto decoded = decode_label_stats(file, path);
    REQUIRE(decoded.has_value());
    CHECK(decoded->size() == direct->size());
    CHECK(decode_label_map(file, path).data == read_label_map(path).data);
  };
  auto with = [](int code, auto values, double slope = 1, double inter = 0) {
    RawImage im;
    im.datatype = code, im.slope = slope, im.inter = inter;
    im.pixdim = {1, 0.5, 0.7, 3, 1, 1, 1, 1};
    im.dim = {3, static_cast<std::int64_t>(values.size()), 1, 1, 1, 1, 1, 1};
    im.data = encode(values, false);
    return write_raw("stats_" + std::to_string(code) + ".nii", build(im));
  };
  same(with(2, sample_values<std::uint8_t>()));
  same(with(256, sample_values<std::int8_t>()));
  same(with(4, sample_values<std::int16_t>()));
  same(with(512, sample_values<std::uint16_t>()));
  same(with(8, sample_values<std::int32_t>()));
  same(with(768, sample_values<std::uint32_t>()));
  same(with(1024, sample_values<std::int64_t>()));
  same(with(1280, sample_values<std::uint64_t>()));
  same(with(16, sample_values<float>()));
  same(with(64, sample_values<double>()));
  same(with(2, sample_values<std::uint8_t>(), 2.0, -3.0));  // scaled: labels -3, -1, 1, ...
  same(with(8, sample_values<std::int32_t>(), -1.0, 5.0));
  // More than 4096 distinct values in runs: the sorted-copy path.
  std::vector<std::int32_t> many(20000);
  Rng rng(3);
  for (auto& v : many) v = static_cast<std::int32_t>(rng.below(9000)) - 100;
  same(with(8, many));
  std::vector<double> many_f(many.begin(), many.end());
  same(with(64, many_f));
  // A float image that is not a label map is a scalar image; an integer one out of range throws.
  std::vector<float> fractions = sample_values<float>();
  fractions[4] = 0.25f;
  CHECK_FALSE(read_label_stats(with(16, fractions)).has_value());
  std::vector<std::uint32_t> big = sample_values<std::uint32_t>();
  big[2] = 3000000000u;
  CHECK_THROWS_WITH_AS(read_label_stats(with(768, big)), doctest::Contains("int32 range"), FileError);
  CHECK_THROWS_WITH_AS(read_label_stats(with(2, sample_values<std::uint8_t>(), 0.5)), doctest::Contains("not an integer"),
                       FileError);
}

TEST_CASE("nifti: read_label_stats on the real label maps" * pm::test::needs_shared_data()) {
  for (const char* name : {"amos_0013_ct_labels.nii.gz", "amos_0013_ct_bladder.nii.gz", "msd_prostate_mri_zones.nii.gz"}) {
    CAPTURE(name);
    const auto direct = read_label_stats(real_mask(name));
    REQUIRE(direct.has_value());
    const auto reference = label_stats(read_label_map(real_mask(name)));
    REQUIRE(direct->size() == reference.size());
    for (std::size_t k = 0; k < reference.size(); ++k) {
      CHECK((*direct)[k].label == reference[k].label);
      CHECK((*direct)[k].voxels == reference[k].voxels);
    }
  }
}
