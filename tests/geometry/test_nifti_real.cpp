// NIfTI on the real label maps of ../shared/data (skipped visibly without them), size limits and
// label statistics.
#include <doctest/doctest.h>

#include "tests/geometry/nifti_test_util.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;
using namespace pm::test::nifti;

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
