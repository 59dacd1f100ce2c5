#include <doctest/doctest.h>

#include "tests/geometry/nifti_test_util.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;
using namespace pm::test::nifti;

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
  // A grid beyond a body in mm: shifted 2 km by the sform, or 1 km voxels (the last corner at 3 km).
  auto shifted = [](double x) {
    return [x](RawImage& im) { im.sform_code = 1, im.srow = {1, 0, 0, x, 0, 1, 0, 0, 0, 0, 1, 0}; };
  };
  check_throws_naming(variant("far.nii", shifted(-2e6)), "grid's corners up to 2e+06 mm from the origin");
  check_throws_naming(variant("wide.nii", [](RawImage& im) { im.pixdim = {1, 1, 1, 1e6, 1, 1, 1, 1}; }),
                      "up to 3e+06 mm");
  CHECK(read_label_map(variant("near.nii", shifted(-9e5))).data.size() == 24);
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
