#include "geometry/morphology.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Dense>  // Volume::spacing / voxel_volume

#include "common/error.h"

namespace pm::geo {
namespace {

// Connected components by run-length union-find. A box of nx x ny x nz voxels is read row by row
// (a row: fixed j, k); each maximal run of set voxels in a row is a node; runs of earlier rows
// that touch it are united. Memory is O(runs), time O(voxels + runs), no recursion or queue.
struct Run {
  int i0, i1;  // inclusive
};

struct RunComponents {
  std::array<int, 3> n{};
  std::vector<Run> runs;                   // in i-fastest order: by row, then by i0
  std::vector<std::size_t> row_begin;      // runs of row r = j + ny * k: [row_begin[r], row_begin[r + 1])
  std::vector<std::int32_t> component;     // per run, 1-based, numbered by first voxel
  std::vector<std::int64_t> sizes;         // per component

  std::size_t row(int j, int k) const { return static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * k; }
};

class UnionFind {
public:
  std::size_t add() {
    parent_.push_back(parent_.size());
    return parent_.size() - 1;
  }
  std::size_t find(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];  // path halving
    return x;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a), b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);  // the older run stays the root
  }

private:
  std::vector<std::size_t> parent_;
};

// `fill_row(j, k, row)` writes the nx values (0/1) of row (j, k) into `row`.
template <class FillRow>
RunComponents run_components(std::array<int, 3> n, Connectivity connectivity, FillRow&& fill_row) {
  RunComponents rc;
  rc.n = n;
  rc.row_begin.reserve(static_cast<std::size_t>(n[1]) * n[2] + 1);
  std::vector<std::uint8_t> row(static_cast<std::size_t>(n[0]));
  UnionFind sets;
  // Earlier rows that can touch row (j, k): 6-connectivity shares a face only, 26 also edges and
  // corners, in which case runs touch when their i ranges overlap after growing by one.
  const bool wide = connectivity == Connectivity::twenty_six;
  const int slack = wide ? 1 : 0;
  std::vector<std::array<int, 2>> earlier = {{-1, 0}, {0, -1}};
  if (wide) earlier = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j) {
      rc.row_begin.push_back(rc.runs.size());
      fill_row(j, k, row.data());
      for (int i = 0; i < n[0];) {
        if (!row[i]) {
          ++i;
          continue;
        }
        const int start = i;
        while (i < n[0] && row[i]) ++i;
        rc.runs.push_back({start, i - 1});
        sets.add();
      }
      const std::size_t mine_begin = rc.row_begin.back(), mine_end = rc.runs.size();
      for (const auto& [dj, dk] : earlier) {
        const int oj = j + dj, ok = k + dk;
        if (oj < 0 || ok < 0 || oj >= n[1]) continue;
        const std::size_t r = rc.row(oj, ok);
        std::size_t a = mine_begin, b = rc.row_begin[r];
        const std::size_t b_end = rc.row_begin[r + 1];
        while (a < mine_end && b < b_end) {  // two sorted run lists: merge-walk
          const Run& x = rc.runs[a];
          const Run& y = rc.runs[b];
          if (y.i0 - slack <= x.i1 && x.i0 <= y.i1 + slack) sets.unite(a, b);
          if (x.i1 < y.i1) ++a; else ++b;
        }
      }
    }
  rc.row_begin.push_back(rc.runs.size());
  // Runs are in i-fastest order, so a component's first run holds its first voxel.
  std::vector<std::int32_t> root_label(rc.runs.size(), 0);
  rc.component.resize(rc.runs.size());
  for (std::size_t r = 0; r < rc.runs.size(); ++r) {
    std::int32_t& label = root_label[sets.find(r)];
    if (label == 0) {
      rc.sizes.push_back(0);
      label = static_cast<std::int32_t>(rc.sizes.size());
    }
    rc.component[r] = label;
    rc.sizes[label - 1] += rc.runs[r].i1 - rc.runs[r].i0 + 1;
  }
  return rc;
}

// Calls fn(run, j, k) for every run, in order.
template <class Fn>
void for_each_run(const RunComponents& rc, Fn&& fn) {
  for (int k = 0; k < rc.n[2]; ++k)
    for (int j = 0; j < rc.n[1]; ++j) {
      const std::size_t r = rc.row(j, k);
      for (std::size_t x = rc.row_begin[r]; x < rc.row_begin[r + 1]; ++x) fn(x, j, k);
    }
}

RunComponents mask_components(const Mask& mask, const VoxelBox& box, Connectivity connectivity) {
  const std::array<int, 3> n{box.end[0] - box.begin[0], box.end[1] - box.begin[1], box.end[2] - box.begin[2]};
  return run_components(n, connectivity, [&](int j, int k, std::uint8_t* row) {
    const std::uint8_t* src = mask.data.data() + mask.index(box.begin[0], box.begin[1] + j, box.begin[2] + k);
    for (int i = 0; i < n[0]; ++i) row[i] = src[i] ? 1 : 0;
  });
}

Mask binary_copy(const Mask& mask) {
  Mask out(mask.dims, mask.voxel_to_world, 0);
  for (std::size_t v = 0; v < mask.size(); ++v) out.data[v] = mask.data[v] ? 1 : 0;
  return out;
}

Eigen::Matrix4d translated(const Eigen::Matrix4d& A, const std::array<int, 3>& origin) {
  Eigen::Matrix4d out = A;
  out.block<3, 1>(0, 3) = (A * Eigen::Vector4d(origin[0], origin[1], origin[2], 1.0)).head<3>();
  return out;
}

}  // namespace

VoxelBox bounding_box(const Mask& mask) {
  VoxelBox b;
  b.begin = mask.dims;
  for (int k = 0; k < mask.dims[2]; ++k)
    for (int j = 0; j < mask.dims[1]; ++j) {
      const std::uint8_t* row = mask.data.data() + mask.index(0, j, k);
      const std::uint8_t* end = row + mask.dims[0];
      const std::uint8_t* first = std::find_if(row, end, [](std::uint8_t v) { return v != 0; });
      if (first == end) continue;
      const std::uint8_t* last = end - 1;
      while (!*last) --last;
      b.begin = {std::min(b.begin[0], static_cast<int>(first - row)), std::min(b.begin[1], j), std::min(b.begin[2], k)};
      b.end = {std::max(b.end[0], static_cast<int>(last - row) + 1), std::max(b.end[1], j + 1), std::max(b.end[2], k + 1)};
    }
  if (b.empty()) b = VoxelBox{};
  return b;
}

Components connected_components(const Mask& mask, Connectivity connectivity) {
  Components out;
  out.labels = LabelMap(mask.dims, mask.voxel_to_world, 0);
  const VoxelBox box = bounding_box(mask);
  if (box.empty()) return out;
  const RunComponents rc = mask_components(mask, box, connectivity);
  for_each_run(rc, [&](std::size_t x, int j, int k) {
    std::int32_t* dst = out.labels.data.data() + out.labels.index(box.begin[0], box.begin[1] + j, box.begin[2] + k);
    std::fill(dst + rc.runs[x].i0, dst + rc.runs[x].i1 + 1, rc.component[x]);
  });
  out.sizes = rc.sizes;
  return out;
}

KeepLargestResult keep_largest_component(const Mask& mask, Connectivity connectivity) {
  KeepLargestResult out;
  out.mask = Mask(mask.dims, mask.voxel_to_world, 0);
  const VoxelBox box = bounding_box(mask);
  if (box.empty()) return out;
  const RunComponents rc = mask_components(mask, box, connectivity);
  const auto largest = std::max_element(rc.sizes.begin(), rc.sizes.end());  // first of equal maxima
  const auto keep = static_cast<std::int32_t>(largest - rc.sizes.begin() + 1);
  for_each_run(rc, [&](std::size_t x, int j, int k) {
    if (rc.component[x] != keep) return;
    std::uint8_t* dst = out.mask.data.data() + out.mask.index(box.begin[0], box.begin[1] + j, box.begin[2] + k);
    std::fill(dst + rc.runs[x].i0, dst + rc.runs[x].i1 + 1, std::uint8_t{1});
  });
  out.report.num_components = static_cast<int>(rc.sizes.size());
  out.report.voxels_kept = *largest;
  for (const std::int64_t s : rc.sizes) out.report.voxels_removed += s;
  out.report.voxels_removed -= *largest;
  return out;
}

FillResult fill_cavities(const Mask& mask, Connectivity foreground) {
  FillResult out;
  out.mask = binary_copy(mask);
  const VoxelBox box = bounding_box(mask);
  if (box.empty()) return out;
  // Background outside the foreground's box reaches the border along a straight line, so a
  // one-voxel frame of background around the box stands for "outside". The frame is one
  // component (run 0, numbered 1); every other background component is a cavity.
  const std::array<int, 3> n{box.end[0] - box.begin[0] + 2, box.end[1] - box.begin[1] + 2, box.end[2] - box.begin[2] + 2};
  const Connectivity background = foreground == Connectivity::six ? Connectivity::twenty_six : Connectivity::six;
  const RunComponents rc = run_components(n, background, [&](int j, int k, std::uint8_t* row) {
    std::fill(row, row + n[0], std::uint8_t{1});
    if (j == 0 || k == 0 || j == n[1] - 1 || k == n[2] - 1) return;
    const std::uint8_t* src = mask.data.data() + mask.index(box.begin[0], box.begin[1] + j - 1, box.begin[2] + k - 1);
    for (int i = 1; i < n[0] - 1; ++i) row[i] = src[i - 1] ? 0 : 1;
  });
  PELVIMESH_ASSERT(!rc.component.empty() && rc.component[0] == 1);
  out.report.num_cavities = static_cast<int>(rc.sizes.size()) - 1;
  for_each_run(rc, [&](std::size_t x, int j, int k) {
    if (rc.component[x] == 1) return;
    // Cavity runs never touch the frame, so i0 >= 1 and 1 <= j, k <= n - 2.
    std::uint8_t* dst = out.mask.data.data() + out.mask.index(box.begin[0] - 1, box.begin[1] + j - 1, box.begin[2] + k - 1);
    std::fill(dst + rc.runs[x].i0, dst + rc.runs[x].i1 + 1, std::uint8_t{1});
    out.report.voxels_filled += rc.runs[x].i1 - rc.runs[x].i0 + 1;
  });
  return out;
}

std::vector<std::array<int, 3>> structuring_offsets(const Mask& mask, const ClosingOptions& options) {
  if (!std::isfinite(options.radius) || options.radius < 0)
    throw InputError("closing radius: expected a finite value >= 0, got " + std::to_string(options.radius));
  const Eigen::Vector3d step = options.unit == RadiusUnit::mm ? mask.spacing() : Eigen::Vector3d::Ones();
  const double r = options.radius * (1 + 1e-9);  // a voxel exactly at the radius belongs to the element
  std::array<int, 3> reach{};
  for (int d = 0; d < 3; ++d) reach[d] = static_cast<int>(std::floor(r / step[d]));
  std::vector<std::array<int, 3>> out;
  for (int dk = -reach[2]; dk <= reach[2]; ++dk)
    for (int dj = -reach[1]; dj <= reach[1]; ++dj)
      for (int di = -reach[0]; di <= reach[0]; ++di) {
        const int axes_used = (di != 0) + (dj != 0) + (dk != 0);
        const double length = Eigen::Vector3d(di * step[0], dj * step[1], dk * step[2]).norm();
        const bool keep = options.shape == StructuringElement::cross ? axes_used <= 1 : length <= r;
        if (keep) out.push_back({di, dj, dk});
      }
  return out;
}

Mask close_mask(const Mask& mask, const ClosingOptions& options) {
  const auto element = structuring_offsets(mask, options);
  Mask out = binary_copy(mask);
  const VoxelBox box = bounding_box(mask);
  if (box.empty() || element.size() <= 1) return out;
  std::array<int, 3> reach{};
  for (const auto& o : element)
    for (int d = 0; d < 3; ++d) reach[d] = std::max(reach[d], std::abs(o[d]));
  // Work grid: the box grown by 2 x reach, not clipped to the image (beyond it: background).
  std::array<int, 3> lo{}, n{};
  for (int d = 0; d < 3; ++d) {
    lo[d] = box.begin[d] - 2 * reach[d];
    n[d] = box.end[d] - box.begin[d] + 4 * reach[d];
  }
  const std::ptrdiff_t sj = n[0], sk = static_cast<std::ptrdiff_t>(n[0]) * n[1];
  std::vector<std::ptrdiff_t> shift;
  for (const auto& o : element) shift.push_back(o[0] + sj * o[1] + sk * o[2]);
  auto cell = [&](int i, int j, int k) { return (i - lo[0]) + sj * (j - lo[1]) + sk * (k - lo[2]); };
  std::vector<std::uint8_t> dilated(static_cast<std::size_t>(sk * n[2]), 0);
  for (int k = box.begin[2]; k < box.end[2]; ++k)
    for (int j = box.begin[1]; j < box.end[1]; ++j)
      for (int i = box.begin[0]; i < box.end[0]; ++i)
        if (mask.at(i, j, k))
          for (const std::ptrdiff_t s : shift) dilated[static_cast<std::size_t>(cell(i, j, k) + s)] = 1;
  // Erosion of the dilation, at image voxels within reach of the box (the only ones it can set).
  for (int k = std::max(0, box.begin[2] - reach[2]); k < std::min(mask.dims[2], box.end[2] + reach[2]); ++k)
    for (int j = std::max(0, box.begin[1] - reach[1]); j < std::min(mask.dims[1], box.end[1] + reach[1]); ++j)
      for (int i = std::max(0, box.begin[0] - reach[0]); i < std::min(mask.dims[0], box.end[0] + reach[0]); ++i) {
        const std::ptrdiff_t c = cell(i, j, k);
        if (!dilated[static_cast<std::size_t>(c)]) continue;
        bool inside = true;
        for (const std::ptrdiff_t s : shift)
          if (!dilated[static_cast<std::size_t>(c + s)]) {
            inside = false;
            break;
          }
        if (inside) out.at(i, j, k) = 1;
      }
  return out;
}

CropResult crop_to_bounding_box(const Mask& mask, int padding) {
  if (padding < 0) throw InputError("crop padding: expected >= 0, got " + std::to_string(padding));
  const VoxelBox box = bounding_box(mask);
  if (box.empty()) throw InputError("crop_to_bounding_box: the mask is empty");
  CropResult out;
  std::array<int, 3> dims{};
  std::int64_t voxels = 1;
  for (int d = 0; d < 3; ++d) {
    const std::int64_t size = std::int64_t{box.end[d]} - box.begin[d] + 2 * std::int64_t{padding};
    voxels *= size;
    if (voxels > std::numeric_limits<std::int32_t>::max())
      throw InputError("crop padding: " + std::to_string(padding) + " voxels makes the image too large");
    out.origin[d] = box.begin[d] - padding;
    dims[d] = static_cast<int>(size);
  }
  out.mask = Mask(dims, translated(mask.voxel_to_world, out.origin), 0);
  for (int k = box.begin[2]; k < box.end[2]; ++k)
    for (int j = box.begin[1]; j < box.end[1]; ++j)
      for (int i = box.begin[0]; i < box.end[0]; ++i)
        out.mask.at(i - out.origin[0], j - out.origin[1], k - out.origin[2]) = mask.at(i, j, k) ? 1 : 0;
  return out;
}

}  // namespace pm::geo
