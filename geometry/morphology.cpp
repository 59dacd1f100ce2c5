#include "geometry/morphology.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Dense>  // Volume::spacing / voxel_volume

#include "common/error.h"

namespace pm::geo {
namespace {

// A box of the mask copied into a grid with a one-voxel frame, so that the neighbours of any
// box voxel are in the grid and flood fills need no bounds checks.
struct FramedGrid {
  VoxelBox box;
  std::array<std::ptrdiff_t, 3> size{};  // box size + 2
  std::ptrdiff_t stride_j = 0, stride_k = 0;

  explicit FramedGrid(const VoxelBox& b) : box(b) {
    for (int d = 0; d < 3; ++d) size[d] = b.end[d] - b.begin[d] + 2;
    stride_j = size[0];
    stride_k = size[0] * size[1];
  }
  std::size_t cells() const { return static_cast<std::size_t>(size[0] * size[1] * size[2]); }
  // Grid index of box-local voxel (i, j, k), 0 <= i < box size.
  std::size_t at(int i, int j, int k) const {
    return static_cast<std::size_t>((i + 1) + stride_j * (j + 1) + stride_k * (k + 1));
  }
  std::vector<std::ptrdiff_t> neighbour_offsets(Connectivity c) const {
    std::vector<std::ptrdiff_t> out;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int manhattan = std::abs(di) + std::abs(dj) + std::abs(dk);
          if (manhattan == 0 || (c == Connectivity::six && manhattan > 1)) continue;
          out.push_back(di + stride_j * dj + stride_k * dk);
        }
    return out;
  }
  // Calls fn(grid index, mask index) for every voxel of the box in i-fastest order.
  template <class Fn>
  void for_each(const Mask& mask, Fn&& fn) const {
    for (int k = box.begin[2]; k < box.end[2]; ++k)
      for (int j = box.begin[1]; j < box.end[1]; ++j) {
        const std::size_t g = at(0, j - box.begin[1], k - box.begin[2]);
        const std::size_t m = mask.index(box.begin[0], j, k);
        for (int i = 0; i < box.end[0] - box.begin[0]; ++i) fn(g + i, m + i);
      }
  }
};

// Breadth-first flood from `seed`: every cell reachable through cells equal to `from` is set to
// `to` and passed to visit(cell). Returns the number of cells visited.
template <class T, class Visit>
std::int64_t flood(std::vector<T>& cells, std::size_t seed, T from, T to, const std::vector<std::ptrdiff_t>& offsets,
                   std::vector<std::size_t>& queue, Visit&& visit) {
  queue.clear();
  queue.push_back(seed);
  cells[seed] = to;
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::size_t c = queue[head];
    visit(c);
    for (const std::ptrdiff_t o : offsets) {
      const std::size_t n = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(c) + o);
      if (cells[n] == from) {
        cells[n] = to;
        queue.push_back(n);
      }
    }
  }
  return static_cast<std::int64_t>(queue.size());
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
      int first = -1, last = -1;
      for (int i = 0; i < mask.dims[0]; ++i)
        if (row[i]) {
          if (first < 0) first = i;
          last = i;
        }
      if (first < 0) continue;
      b.begin = {std::min(b.begin[0], first), std::min(b.begin[1], j), std::min(b.begin[2], k)};
      b.end = {std::max(b.end[0], last + 1), std::max(b.end[1], j + 1), std::max(b.end[2], k + 1)};
    }
  if (b.empty()) b = VoxelBox{};
  return b;
}

Components connected_components(const Mask& mask, Connectivity connectivity) {
  Components out;
  out.labels = LabelMap(mask.dims, mask.voxel_to_world, 0);
  const VoxelBox box = bounding_box(mask);
  if (box.empty()) return out;
  const FramedGrid grid(box);
  // -1: unvisited foreground, 0: background or frame, > 0: component label.
  std::vector<std::int32_t> cells(grid.cells(), 0);
  grid.for_each(mask, [&](std::size_t g, std::size_t m) { cells[g] = mask.data[m] ? -1 : 0; });
  const auto offsets = grid.neighbour_offsets(connectivity);
  std::vector<std::size_t> queue;
  grid.for_each(mask, [&](std::size_t g, std::size_t) {
    if (cells[g] != -1) return;
    const auto label = static_cast<std::int32_t>(out.sizes.size() + 1);
    out.sizes.push_back(flood(cells, g, std::int32_t{-1}, label, offsets, queue, [](std::size_t) {}));
  });
  grid.for_each(mask, [&](std::size_t g, std::size_t m) { out.labels.data[m] = cells[g]; });
  return out;
}

KeepLargestResult keep_largest_component(const Mask& mask, Connectivity connectivity) {
  const Components c = connected_components(mask, connectivity);
  KeepLargestResult out;
  out.mask = Mask(mask.dims, mask.voxel_to_world, 0);
  out.report.num_components = c.count();
  if (c.count() == 0) return out;
  const auto largest = std::max_element(c.sizes.begin(), c.sizes.end());  // first of equal maxima
  const auto keep = static_cast<std::int32_t>(largest - c.sizes.begin() + 1);
  for (std::size_t v = 0; v < mask.size(); ++v) out.mask.data[v] = c.labels.data[v] == keep ? 1 : 0;
  out.report.voxels_kept = *largest;
  for (const std::int64_t s : c.sizes) out.report.voxels_removed += s;
  out.report.voxels_removed -= *largest;
  return out;
}

FillResult fill_cavities(const Mask& mask, Connectivity foreground) {
  FillResult out;
  out.mask = Mask(mask.dims, mask.voxel_to_world, 0);
  for (std::size_t v = 0; v < mask.size(); ++v) out.mask.data[v] = mask.data[v] ? 1 : 0;
  const VoxelBox box = bounding_box(mask);
  if (box.empty()) return out;
  // Background outside the foreground's box reaches the border along a straight line, so the
  // frame around the box stands for "outside" and the flood starts from the box's outer layer.
  const FramedGrid grid(box);
  enum : std::uint8_t { background = 0, object = 1, outside = 2, cavity = 3 };
  std::vector<std::uint8_t> cells(grid.cells(), outside);
  grid.for_each(mask, [&](std::size_t g, std::size_t m) { cells[g] = mask.data[m] ? object : background; });
  const auto offsets = grid.neighbour_offsets(foreground == Connectivity::six ? Connectivity::twenty_six : Connectivity::six);
  std::vector<std::size_t> queue;
  const std::array<int, 3> n{box.end[0] - box.begin[0], box.end[1] - box.begin[1], box.end[2] - box.begin[2]};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const bool on_layer = i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1;
        if (!on_layer && i == 1) i = n[0] - 2;  // skip the interior of the row
        const std::size_t g = grid.at(i, j, k);
        if (on_layer && cells[g] == background)
          flood(cells, g, std::uint8_t{background}, std::uint8_t{outside}, offsets, queue, [](std::size_t) {});
      }
  grid.for_each(mask, [&](std::size_t g, std::size_t m) {
    if (cells[g] == background) {
      ++out.report.num_cavities;
      out.report.voxels_filled +=
          flood(cells, g, std::uint8_t{background}, std::uint8_t{cavity}, offsets, queue, [](std::size_t) {});
    }
    if (cells[g] == cavity) out.mask.data[m] = 1;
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
  Mask out(mask.dims, mask.voxel_to_world, 0);
  for (std::size_t v = 0; v < mask.size(); ++v) out.data[v] = mask.data[v] ? 1 : 0;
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
  for (int d = 0; d < 3; ++d) {
    out.origin[d] = box.begin[d] - padding;
    dims[d] = box.end[d] - box.begin[d] + 2 * padding;
  }
  out.mask = Mask(dims, translated(mask.voxel_to_world, out.origin), 0);
  for (int k = box.begin[2]; k < box.end[2]; ++k)
    for (int j = box.begin[1]; j < box.end[1]; ++j)
      for (int i = box.begin[0]; i < box.end[0]; ++i)
        out.mask.at(i - out.origin[0], j - out.origin[1], k - out.origin[2]) = mask.at(i, j, k) ? 1 : 0;
  return out;
}

}  // namespace pm::geo
