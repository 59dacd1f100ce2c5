#include "recon/phantom/segmentation_noise.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "common/error.h"

namespace pm::phantom {

SegmentationNoise noise_preset(NoiseLevel level) {
  switch (level) {
    case NoiseLevel::none: return {};
    case NoiseLevel::mild: return {0.7, 0.15, 1, 2, 1};
    case NoiseLevel::strong: return {1.0, 0.30, 2, 6, 3};
  }
  return {};
}

namespace {

// A smooth field on one slice: sum of three random plane waves (wavelength 8-30 voxels),
// scaled so that |value| <= amplitude.
struct WaveField {
  double kx[3], ky[3], phase[3];
  double amplitude;
  WaveField(Rng& rng, double amp) : amplitude(amp) {
    for (int w = 0; w < 3; ++w) {
      const double length = rng.uniform(8.0, 30.0), dir = rng.uniform(0.0, 2.0 * std::numbers::pi);
      kx[w] = 2.0 * std::numbers::pi / length * std::cos(dir);
      ky[w] = 2.0 * std::numbers::pi / length * std::sin(dir);
      phase[w] = rng.uniform(0.0, 2.0 * std::numbers::pi);
    }
  }
  double operator()(int i, int j) const {
    double v = 0.0;
    for (int w = 0; w < 3; ++w) v += std::cos(kx[w] * i + ky[w] * j + phase[w]);
    return amplitude * v / 3.0;
  }
};

void jitter_boundaries(geo::LabelMap& out, const geo::LabelMap& in, double amplitude, Rng& rng) {
  const auto& d = in.dims;
  for (int k = 0; k < d[2]; ++k) {
    const WaveField gx(rng, amplitude), gy(rng, amplitude);
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i) {
        const int l = in.at(i, j, k);
        const bool boundary = (i > 0 && in.at(i - 1, j, k) != l) || (i + 1 < d[0] && in.at(i + 1, j, k) != l) ||
                              (j > 0 && in.at(i, j - 1, k) != l) || (j + 1 < d[1] && in.at(i, j + 1, k) != l);
        if (!boundary) continue;
        const int si = std::clamp(i + static_cast<int>(std::lround(gx(i, j))), 0, d[0] - 1);
        const int sj = std::clamp(j + static_cast<int>(std::lround(gy(i, j))), 0, d[1] - 1);
        out.at(i, j, k) = in.at(si, sj, k);
      }
  }
}

void shift_slices(geo::LabelMap& labels, double fraction, int max_shift, Rng& rng) {
  const auto& d = labels.dims;
  std::vector<std::int32_t> slice(static_cast<std::size_t>(d[0]) * d[1]);
  for (int k = 0; k < d[2]; ++k) {
    if (!(rng.uniform() < fraction) || max_shift < 1) continue;
    int di = 0, dj = 0;
    while (di == 0 && dj == 0) {
      di = static_cast<int>(rng.below(2 * max_shift + 1)) - max_shift;
      dj = static_cast<int>(rng.below(2 * max_shift + 1)) - max_shift;
    }
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i) {
        const int si = i - di, sj = j - dj;
        slice[i + static_cast<std::size_t>(d[0]) * j] =
            (si >= 0 && sj >= 0 && si < d[0] && sj < d[1]) ? labels.at(si, sj, k) : 0;
      }
    std::copy(slice.begin(), slice.end(), labels.data.begin() + static_cast<std::ptrdiff_t>(labels.index(0, 0, k)));
  }
}

struct LabelBox {
  int label;
  std::array<int, 3> lo, hi;
};

std::vector<LabelBox> label_boxes(const geo::LabelMap& labels) {
  std::vector<LabelBox> boxes;  // sorted by label
  const auto& d = labels.dims;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i) {
        const int l = labels.at(i, j, k);
        if (l == 0) continue;
        auto it = std::lower_bound(boxes.begin(), boxes.end(), l, [](const LabelBox& b, int v) { return b.label < v; });
        if (it == boxes.end() || it->label != l) it = boxes.insert(it, {l, {i, j, k}, {i, j, k}});
        it->lo = {std::min(it->lo[0], i), std::min(it->lo[1], j), std::min(it->lo[2], k)};
        it->hi = {std::max(it->hi[0], i), std::max(it->hi[1], j), std::max(it->hi[2], k)};
      }
  return boxes;
}

// Calls fn(i, j) for the in-plane disc of radius r around (ci, cj) inside the image.
template <class F>
void for_disc(const geo::LabelMap& labels, int ci, int cj, int r, F&& fn) {
  for (int dj = -r; dj <= r; ++dj)
    for (int di = -r; di <= r; ++di) {
      const int i = ci + di, j = cj + dj;
      if (di * di + dj * dj <= r * r && i >= 0 && j >= 0 && i < labels.dims[0] && j < labels.dims[1]) fn(i, j);
    }
}

void add_islands(geo::LabelMap& labels, const std::vector<LabelBox>& boxes, int count, Rng& rng) {
  for (int n = 0; n < count && !boxes.empty(); ++n) {
    const LabelBox& b = boxes[rng.below(boxes.size())];
    for (int attempt = 0; attempt < 50; ++attempt) {
      const int i = b.lo[0] - 8 + static_cast<int>(rng.below(b.hi[0] - b.lo[0] + 17));
      const int j = b.lo[1] - 8 + static_cast<int>(rng.below(b.hi[1] - b.lo[1] + 17));
      const int k = b.lo[2] + static_cast<int>(rng.below(b.hi[2] - b.lo[2] + 1));
      const int r = 1 + static_cast<int>(rng.below(2));
      if (!labels.contains(i, j, k) || labels.at(i, j, k) != 0) continue;
      bool clear = true;  // keep islands apart from every organ (an island, not a bump)
      for_disc(labels, i, j, r + 1, [&](int x, int y) { clear = clear && labels.at(x, y, k) == 0; });
      if (!clear) continue;
      for_disc(labels, i, j, r, [&](int x, int y) { labels.at(x, y, k) = b.label; });
      break;
    }
  }
}

void add_holes(geo::LabelMap& labels, const std::vector<LabelBox>& boxes, int count, Rng& rng) {
  for (int n = 0; n < count && !boxes.empty(); ++n) {
    const LabelBox& b = boxes[rng.below(boxes.size())];
    for (int attempt = 0; attempt < 200; ++attempt) {
      const int i = b.lo[0] + static_cast<int>(rng.below(b.hi[0] - b.lo[0] + 1));
      const int j = b.lo[1] + static_cast<int>(rng.below(b.hi[1] - b.lo[1] + 1));
      const int k = b.lo[2] + static_cast<int>(rng.below(b.hi[2] - b.lo[2] + 1));
      bool deep = true;  // the hole stays enclosed in-plane
      for_disc(labels, i, j, 3, [&](int x, int y) { deep = deep && labels.at(x, y, k) == b.label; });
      if (!deep) continue;
      for_disc(labels, i, j, 1, [&](int x, int y) { labels.at(x, y, k) = 0; });
      break;
    }
  }
}

}  // namespace

geo::LabelMap add_segmentation_noise(const geo::LabelMap& labels, const SegmentationNoise& noise, Rng& rng) {
  if (!(noise.jitter >= 0 && noise.jitter <= 1) || !(noise.shifted_slices >= 0 && noise.shifted_slices <= 1) ||
      noise.max_shift < 0 || noise.islands < 0 || noise.holes < 0)
    throw InputError("segmentation noise: jitter and shifted_slices in [0, 1], counts >= 0");
  geo::LabelMap out = labels;
  if (noise.jitter > 0) jitter_boundaries(out, labels, noise.jitter, rng);
  shift_slices(out, noise.shifted_slices, noise.max_shift, rng);
  const std::vector<LabelBox> boxes = label_boxes(out);
  add_islands(out, boxes, noise.islands, rng);
  add_holes(out, boxes, noise.holes, rng);
  return out;
}

}  // namespace pm::phantom
