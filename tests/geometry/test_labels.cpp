#include <doctest/doctest.h>

#include <map>

#include "common/rng.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;

namespace {

std::string real_mask(const std::string& name) { return pm::test::shared_data("real/masks/" + name); }

LabelMap random_labels(std::uint64_t seed) {
  Rng rng(seed);
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.diagonal() << 0.7, -0.7, 5.0, 1.0;
  LabelMap labels({9, 7, 5}, A, 0);
  // Runs of equal labels, as in real maps, plus negative and large labels.
  for (std::size_t v = 0; v < labels.size();) {
    const int run = 1 + static_cast<int>(rng.below(6));
    const std::int32_t values[] = {0, 0, 0, 1, 2, 7, -3, 100000};
    const std::int32_t l = values[rng.below(8)];
    for (int r = 0; r < run && v < labels.size(); ++r) labels.data[v++] = l;
  }
  return labels;
}

}  // namespace

TEST_CASE("labels: label_stats matches a naive count, sorted, background excluded") {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const LabelMap labels = random_labels(seed);
    std::map<std::int32_t, std::int64_t> naive;
    for (int k = 0; k < 5; ++k)
      for (int j = 0; j < 7; ++j)
        for (int i = 0; i < 9; ++i)
          if (labels.at(i, j, k) != 0) ++naive[labels.at(i, j, k)];
    const auto stats = label_stats(labels);
    REQUIRE(stats.size() == naive.size());
    auto it = naive.begin();
    for (std::size_t s = 0; s < stats.size(); ++s, ++it) {
      CHECK(stats[s].label == it->first);
      CHECK(stats[s].voxels == it->second);
      CHECK(stats[s].volume_ml == doctest::Approx(it->second * 0.7 * 0.7 * 5.0 / 1000.0));
      if (s > 0) CHECK(stats[s - 1].label < stats[s].label);
    }
  }
  CHECK(label_stats(LabelMap({3, 3, 3}, Eigen::Matrix4d::Identity(), 0)).empty());
}

TEST_CASE("labels: extract_label(s) agree with a naive loop") {
  const LabelMap labels = random_labels(3);
  const std::vector<std::int32_t> sets[] = {{7}, {1, 2}, {2, 1, 2}, {-3, 100000}, {0}, {}, {42}};
  for (const auto& wanted : sets) {
    const Mask m = extract_labels(labels, wanted);
    CHECK(m.dims == labels.dims);
    CHECK(m.voxel_to_world == labels.voxel_to_world);
    for (std::size_t v = 0; v < labels.size(); ++v) {
      const bool in = std::find(wanted.begin(), wanted.end(), labels.data[v]) != wanted.end();
      CHECK(m.data[v] == (in ? 1 : 0));
    }
  }
  const Mask seven = extract_label(labels, 7);
  CHECK(seven.data == extract_labels(labels, {7}).data);
  CHECK(count_foreground(seven) > 0);
  CHECK(count_foreground(extract_label(labels, 42)) == 0);
}

// Volumes quoted in data/real/README.md; counts from nibabel (see test_nifti.cpp).
TEST_CASE("labels: real masks have the documented organ volumes" * pm::test::needs_shared_data()) {
  const LabelMap amos = read_label_map(real_mask("amos_0013_ct_labels.nii.gz"));
  const auto stats = label_stats(amos);
  REQUIRE(stats.size() == 15);
  CHECK(stats.front().label == 1);
  CHECK(stats.back().label == 15);
  CHECK(stats[13].label == 14);
  CHECK(stats[13].voxels == 31843);
  CHECK(stats[13].volume_ml == doctest::Approx(97.1149451).epsilon(1e-6));
  CHECK(stats[14].voxels == 26730);
  CHECK(stats[14].volume_ml == doctest::Approx(81.5212914).epsilon(1e-6));
  const Mask bladder = extract_label(amos, 14);
  CHECK(count_foreground(bladder) == 31843);
  CHECK(count_foreground(extract_labels(amos, {14, 15})) == 31843 + 26730);

  const LabelMap zones = read_label_map(real_mask("msd_prostate_mri_zones.nii.gz"));
  const auto zone_stats = label_stats(zones);
  REQUIRE(zone_stats.size() == 2);
  CHECK(zone_stats[0].voxels + zone_stats[1].voxels == 32846);
  CHECK(zone_stats[0].volume_ml + zone_stats[1].volume_ml == doctest::Approx(47.298297).epsilon(1e-6));
  const auto whole = label_stats(read_label_map(real_mask("msd_prostate_mri_whole.nii.gz")));
  REQUIRE(whole.size() == 1);
  CHECK(whole[0].volume_ml == doctest::Approx(47.298297).epsilon(1e-6));
  CHECK(extract_labels(zones, {1, 2}).data == extract_label(read_label_map(real_mask("msd_prostate_mri_whole.nii.gz")), 1).data);
}
