#include <doctest/doctest.h>

#include <chrono>
#include <numeric>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "geometry/morphology.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;

namespace {

std::string real_mask(const std::string& name) { return pm::test::shared_data("real/masks/" + name); }

Mask random_mask(std::array<int, 3> dims, double density, std::uint64_t seed) {
  Rng rng(seed);
  Mask m(dims, Eigen::Matrix4d::Identity(), 0);
  for (auto& v : m.data) v = rng.uniform() < density ? 1 : 0;
  return m;
}

Mask ball(std::array<int, 3> dims, Eigen::Vector3d centre, double r_outer, double r_inner = -1) {
  Mask m(dims, Eigen::Matrix4d::Identity(), 0);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) {
        const double d = (Eigen::Vector3d(i, j, k) - centre).norm();
        m.at(i, j, k) = d <= r_outer && d > r_inner ? 1 : 0;
      }
  return m;
}

bool adjacent(const std::array<int, 3>& a, const std::array<int, 3>& b, Connectivity c) {
  int manhattan = 0, chebyshev = 0;
  for (int d = 0; d < 3; ++d) {
    manhattan += std::abs(a[d] - b[d]);
    chebyshev = std::max(chebyshev, std::abs(a[d] - b[d]));
  }
  return c == Connectivity::six ? manhattan == 1 : chebyshev == 1;
}

// Reference: union-find over every pair of adjacent voxels, then numbering by first voxel.
std::vector<std::int32_t> naive_components(const Mask& m, Connectivity c) {
  std::vector<std::size_t> parent(m.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x];
    return x;
  };
  for (int k = 0; k < m.dims[2]; ++k)
    for (int j = 0; j < m.dims[1]; ++j)
      for (int i = 0; i < m.dims[0]; ++i) {
        if (!m.at(i, j, k)) continue;
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di)
              if (m.contains(i + di, j + dj, k + dk) && m.at(i + di, j + dj, k + dk) &&
                  adjacent({i, j, k}, {i + di, j + dj, k + dk}, c))
                parent[find(m.index(i, j, k))] = find(m.index(i + di, j + dj, k + dk));
      }
  std::vector<std::int32_t> label(m.size(), 0), root_label(m.size(), 0);
  std::int32_t next = 0;
  for (std::size_t v = 0; v < m.size(); ++v) {
    if (!m.data[v]) continue;
    const std::size_t r = find(v);
    if (!root_label[r]) root_label[r] = ++next;
    label[v] = root_label[r];
  }
  return label;
}

// Reference fill: flood the background from every border voxel over the whole image.
Mask naive_fill(const Mask& m, Connectivity foreground) {
  const Connectivity bg = foreground == Connectivity::six ? Connectivity::twenty_six : Connectivity::six;
  Mask reached(m.dims, m.voxel_to_world, 0);
  std::vector<std::array<int, 3>> stack;
  for (int k = 0; k < m.dims[2]; ++k)
    for (int j = 0; j < m.dims[1]; ++j)
      for (int i = 0; i < m.dims[0]; ++i)
        if ((i == 0 || j == 0 || k == 0 || i == m.dims[0] - 1 || j == m.dims[1] - 1 || k == m.dims[2] - 1) &&
            !m.at(i, j, k) && !reached.at(i, j, k)) {
          reached.at(i, j, k) = 1;
          stack.push_back({i, j, k});
        }
  while (!stack.empty()) {
    const auto p = stack.back();
    stack.pop_back();
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const std::array<int, 3> q{p[0] + di, p[1] + dj, p[2] + dk};
          if (m.contains(q[0], q[1], q[2]) && adjacent(p, q, bg) && !m.at(q[0], q[1], q[2]) && !reached.at(q[0], q[1], q[2])) {
            reached.at(q[0], q[1], q[2]) = 1;
            stack.push_back(q);
          }
        }
  }
  Mask out = m;
  for (std::size_t v = 0; v < m.size(); ++v) out.data[v] = m.data[v] || !reached.data[v] ? 1 : 0;
  return out;
}

// Reference closing: every voxel of a grid padded by 2 x reach, brute force over the element.
Mask naive_close(const Mask& m, const std::vector<std::array<int, 3>>& element) {
  int pad = 0;
  for (const auto& o : element) pad = std::max({pad, 2 * std::abs(o[0]), 2 * std::abs(o[1]), 2 * std::abs(o[2])});
  auto get = [&](const Mask& x, int i, int j, int k) { return x.contains(i, j, k) && x.at(i, j, k); };
  const std::array<int, 3> big{m.dims[0] + 2 * pad, m.dims[1] + 2 * pad, m.dims[2] + 2 * pad};
  Mask dilated(big, Eigen::Matrix4d::Identity(), 0);
  for (int k = 0; k < big[2]; ++k)
    for (int j = 0; j < big[1]; ++j)
      for (int i = 0; i < big[0]; ++i)
        for (const auto& o : element)
          if (get(m, i - pad - o[0], j - pad - o[1], k - pad - o[2])) dilated.at(i, j, k) = 1;
  Mask out = m;
  for (int k = 0; k < m.dims[2]; ++k)
    for (int j = 0; j < m.dims[1]; ++j)
      for (int i = 0; i < m.dims[0]; ++i) {
        bool all = true;
        for (const auto& o : element) all = all && get(dilated, i + pad + o[0], j + pad + o[1], k + pad + o[2]);
        out.at(i, j, k) = all ? 1 : 0;
      }
  return out;
}

template <class Fn>
double milliseconds(Fn&& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  fn();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST_CASE("morphology: components match a naive union-find, numbered by first voxel") {
  for (std::uint64_t seed = 0; seed < 12; ++seed)
    for (const Connectivity c : {Connectivity::six, Connectivity::twenty_six}) {
      const Mask m = random_mask({11, 9, 7}, seed % 2 ? 0.3 : 0.12, seed);
      const Components comp = connected_components(m, c);
      CHECK(comp.labels.data == naive_components(m, c));
      std::int64_t total = 0;
      for (const auto s : comp.sizes) total += s;
      CHECK(total == count_foreground(m));
    }
}

TEST_CASE("morphology: two blobs, and 6 vs 26 connectivity on diagonal voxels") {
  Mask m({20, 10, 10}, Eigen::Matrix4d::Identity(), 0);
  const Mask a = ball({20, 10, 10}, {4, 4, 4}, 3), b = ball({20, 10, 10}, {14, 5, 5}, 2);
  for (std::size_t v = 0; v < m.size(); ++v) m.data[v] = a.data[v] | b.data[v];
  const Components two = connected_components(m, Connectivity::six);
  REQUIRE(two.count() == 2);
  CHECK(two.sizes[0] == count_foreground(a));  // the blob at lower k is met first
  CHECK(two.sizes[1] == count_foreground(b));
  const KeepLargestResult largest = keep_largest_component(m, Connectivity::twenty_six);
  CHECK(largest.mask.data == a.data);
  CHECK(largest.report.num_components == 2);
  CHECK(largest.report.voxels_kept == count_foreground(a));
  CHECK(largest.report.voxels_removed == count_foreground(b));

  Mask diag({4, 4, 4}, Eigen::Matrix4d::Identity(), 0);
  diag.at(1, 1, 1) = diag.at(2, 2, 1) = 1;  // share an edge
  CHECK(connected_components(diag, Connectivity::six).count() == 2);
  CHECK(connected_components(diag, Connectivity::twenty_six).count() == 1);
  diag.at(2, 2, 1) = 0, diag.at(2, 2, 2) = 1;  // share a corner
  CHECK(connected_components(diag, Connectivity::six).count() == 2);
  CHECK(connected_components(diag, Connectivity::twenty_six).count() == 1);

  const Mask empty({3, 3, 3}, Eigen::Matrix4d::Identity(), 0);
  CHECK(connected_components(empty, Connectivity::six).count() == 0);
  CHECK(keep_largest_component(empty, Connectivity::six).report.voxels_kept == 0);
}

TEST_CASE("morphology: a hollow sphere is filled, a ring's hole is not") {
  const Mask shell = ball({21, 21, 21}, {10, 10, 10}, 8, 5);
  const Mask solid = ball({21, 21, 21}, {10, 10, 10}, 8);
  for (const Connectivity c : {Connectivity::six, Connectivity::twenty_six}) {
    const FillResult filled = fill_cavities(shell, c);
    CHECK(filled.mask.data == solid.data);
    CHECK(filled.report.num_cavities == 1);
    CHECK(filled.report.voxels_filled == count_foreground(solid) - count_foreground(shell));
  }
  // Torus around the k axis: its hole reaches the border, nothing to fill.
  Mask ring({24, 24, 9}, Eigen::Matrix4d::Identity(), 0);
  for (int k = 0; k < 9; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        const double rho = std::hypot(i - 11.5, j - 11.5);
        ring.at(i, j, k) = std::hypot(rho - 7.0, k - 4.0) <= 2.5 ? 1 : 0;
      }
  for (const Connectivity c : {Connectivity::six, Connectivity::twenty_six}) {
    const FillResult f = fill_cavities(ring, c);
    CHECK(f.mask.data == ring.data);
    CHECK(f.report.num_cavities == 0);
  }
  // A shell cut open by the image border keeps its inside.
  const Mask cut = ball({21, 21, 14}, {10, 10, 10}, 8, 5);
  CHECK(fill_cavities(cut, Connectivity::six).report.voxels_filled == 0);
}

TEST_CASE("morphology: the background uses the complementary connectivity") {
  // Centre voxel enclosed by its 6 face neighbours only; edges and corners open to the outside.
  Mask m({5, 5, 5}, Eigen::Matrix4d::Identity(), 0);
  for (const auto& o : std::vector<std::array<int, 3>>{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}})
    m.at(2 + o[0], 2 + o[1], 2 + o[2]) = 1;
  // Foreground 26 (background 6): the centre cannot leave through an edge: a cavity.
  CHECK(fill_cavities(m, Connectivity::twenty_six).report.voxels_filled == 1);
  // Foreground 6 (background 26): the centre reaches the outside diagonally.
  CHECK(fill_cavities(m, Connectivity::six).report.voxels_filled == 0);
}

TEST_CASE("morphology: cavity filling matches a naive whole-image flood") {
  for (std::uint64_t seed = 0; seed < 10; ++seed)
    for (const Connectivity c : {Connectivity::six, Connectivity::twenty_six}) {
      const Mask m = random_mask({12, 10, 8}, 0.45 + 0.03 * static_cast<double>(seed % 5), seed);
      const FillResult f = fill_cavities(m, c);
      const Mask expected = naive_fill(m, c);
      CHECK(f.mask.data == expected.data);
      CHECK(f.report.voxels_filled == count_foreground(expected) - count_foreground(m));
    }
}

TEST_CASE("morphology: structuring elements") {
  Mask iso({3, 3, 3}, Eigen::Matrix4d::Identity(), 0);
  auto count = [&](const Mask& m, double r, StructuringElement s, RadiusUnit u) {
    return structuring_offsets(m, {r, u, s}).size();
  };
  CHECK(count(iso, 0, StructuringElement::ball, RadiusUnit::voxels) == 1);
  CHECK(count(iso, 1, StructuringElement::ball, RadiusUnit::voxels) == 7);
  CHECK(count(iso, std::sqrt(2.0), StructuringElement::ball, RadiusUnit::voxels) == 19);
  CHECK(count(iso, std::sqrt(3.0), StructuringElement::ball, RadiusUnit::voxels) == 27);
  CHECK(count(iso, 2, StructuringElement::cross, RadiusUnit::voxels) == 13);
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.diagonal() << 0.7, 0.7, 5.0, 1.0;
  const Mask aniso({3, 3, 3}, A, 0);
  // 1.5 mm: two voxels along i and j (1.4 mm), none along k (5 mm).
  const auto offsets = structuring_offsets(aniso, {1.5, RadiusUnit::mm, StructuringElement::ball});
  for (const auto& o : offsets) CHECK(o[2] == 0);
  CHECK(offsets.size() == 13);  // |(di, dj)| * 0.7 <= 1.5: di^2 + dj^2 <= 4.59
  CHECK_THROWS_AS(close_mask(iso, {-1.0}), InputError);
}

TEST_CASE("morphology: closing matches a naive dilate-erode, contains the input, is idempotent") {
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const Mask m = random_mask({10, 9, 8}, 0.25, seed);
    for (const ClosingOptions options : {ClosingOptions{1.0}, ClosingOptions{std::sqrt(2.0)},
                                         ClosingOptions{2.0, RadiusUnit::voxels, StructuringElement::cross}}) {
      const Mask closed = close_mask(m, options);
      CHECK(closed.data == naive_close(m, structuring_offsets(m, options)).data);
      for (std::size_t v = 0; v < m.size(); ++v) CHECK(closed.data[v] >= m.data[v]);
      CHECK(close_mask(closed, options).data == closed.data);
    }
  }
  // A one-voxel slit between two slabs is bridged inside the image; where the slit meets the
  // border (j or k at 0 or 8) the background beyond the image keeps it open.
  Mask slabs({9, 9, 9}, Eigen::Matrix4d::Identity(), 0);
  for (int k = 0; k < 9; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 9; ++i) slabs.at(i, j, k) = i != 4 ? 1 : 0;
  const Mask closed = close_mask(slabs, {1.0});
  CHECK(count_foreground(closed) == 9 * 9 * 9 - (9 * 9 - 7 * 7));
  for (int k = 1; k < 8; ++k)
    for (int j = 1; j < 8; ++j) CHECK(closed.at(4, j, k) == 1);
}

TEST_CASE("morphology: crop keeps world coordinates, padding may leave the image") {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  A.topRows<3>() << -0.78, 0.1, 0, 200, 0, 0.78, 0.2, -199, 0.05, 0, 5, 1345;
  Mask m({12, 10, 8}, A, 0);
  m.at(0, 3, 2) = m.at(5, 9, 4) = m.at(3, 4, 7) = 1;
  const CropResult c = crop_to_bounding_box(m, 2);
  CHECK(c.origin == std::array<int, 3>{-2, 1, 0});
  CHECK(c.mask.dims == std::array<int, 3>{6 + 4, 7 + 4, 6 + 4});
  CHECK(count_foreground(c.mask) == 3);
  for (int k = 0; k < c.mask.dims[2]; ++k)
    for (int j = 0; j < c.mask.dims[1]; ++j)
      for (int i = 0; i < c.mask.dims[0]; ++i) {
        const int oi = i + c.origin[0], oj = j + c.origin[1], ok = k + c.origin[2];
        const int original = m.contains(oi, oj, ok) ? m.at(oi, oj, ok) : 0;
        CHECK(c.mask.at(i, j, k) == original);
        if (original) CHECK((c.mask.world(i, j, k) - m.world(oi, oj, ok)).norm() < 1e-12);
      }
  const CropResult tight = crop_to_bounding_box(m, 0);
  CHECK(tight.mask.dims == std::array<int, 3>{6, 7, 6});
  CHECK((tight.mask.world(0, 0, 0) - m.world(0, 3, 2)).norm() < 1e-12);
  CHECK_THROWS_AS(crop_to_bounding_box(Mask({2, 2, 2}, A, 0), 1), InputError);
  CHECK_THROWS_AS(crop_to_bounding_box(m, -1), InputError);
  CHECK_THROWS_AS(crop_to_bounding_box(m, 1 << 20), InputError);
}

// Reference values from scipy.ndimage (label on the (k, j, i)-transposed array so that its
// numbering is i-fastest, binary_fill_holes, binary_closing), computed once.
TEST_CASE("morphology: the real AMOS label map" * pm::test::needs_shared_data()) {
  const LabelMap amos = read_label_map(real_mask("amos_0013_ct_labels.nii.gz"));
  const Mask bladder = extract_label(amos, 14);
  CHECK(connected_components(bladder, Connectivity::six).count() == 1);
  CHECK(connected_components(bladder, Connectivity::twenty_six).count() == 1);
  CHECK(fill_cavities(bladder, Connectivity::twenty_six).report.voxels_filled == 0);
  CHECK(count_foreground(close_mask(bladder, {1.0})) - 31843 == 217);
  CHECK(count_foreground(close_mask(bladder, {std::sqrt(2.0)})) - 31843 == 153);
  CHECK(count_foreground(close_mask(bladder, {std::sqrt(3.0)})) - 31843 == 146);

  const Mask liver = extract_label(amos, 6);
  const Components liver6 = connected_components(liver, Connectivity::six);
  CHECK(liver6.count() == 4);
  CHECK(*std::max_element(liver6.sizes.begin(), liver6.sizes.end()) == 373504);
  const KeepLargestResult liver26 = keep_largest_component(liver, Connectivity::twenty_six);
  CHECK(liver26.report.num_components == 2);
  CHECK(liver26.report.voxels_kept == 373507);
  CHECK(liver26.report.voxels_removed == 1);
  CHECK(fill_cavities(liver, Connectivity::twenty_six).report.voxels_filled == 272);

  // Every organ together, the whole 512 x 512 x 82 grid: timings for the report.
  Mask organs(amos.dims, amos.voxel_to_world, 0);
  for (std::size_t v = 0; v < amos.size(); ++v) organs.data[v] = amos.data[v] != 0;
  Components c6, c26;
  FillResult f6, f26;
  const double t_c6 = milliseconds([&] { c6 = connected_components(organs, Connectivity::six); });
  const double t_c26 = milliseconds([&] { c26 = connected_components(organs, Connectivity::twenty_six); });
  KeepLargestResult k26;
  const double t_k26 = milliseconds([&] { k26 = keep_largest_component(organs, Connectivity::twenty_six); });
  const double t_f26 = milliseconds([&] { f26 = fill_cavities(organs, Connectivity::twenty_six); });
  const double t_f6 = milliseconds([&] { f6 = fill_cavities(organs, Connectivity::six); });
  const double t_close = milliseconds([&] { (void)close_mask(bladder, {2.0}); });
  MESSAGE("512x512x82 organs: components 6 " << t_c6 << " ms, 26 " << t_c26 << " ms; keep largest (26) " << t_k26 << " ms; fill (fg 26) " << t_f26
                                             << " ms, (fg 6) " << t_f6 << " ms; bladder closing r=2 " << t_close << " ms");
  CHECK(c6.count() == 5);
  CHECK(c6.sizes == std::vector<std::int64_t>{58573, 1, 730223, 1, 4});
  CHECK(c26.count() == 4);
  CHECK(c26.sizes == std::vector<std::int64_t>{58573, 1, 730227, 1});
  CHECK(f26.report.voxels_filled == 894);
  CHECK(k26.report.voxels_kept == 730227);
  CHECK(k26.report.voxels_removed == 58573 + 2);
  CHECK(f6.report.voxels_filled == 719);
}
