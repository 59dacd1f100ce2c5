// The inner loop of PointGrid's queries: the nearest of a few runs of points kept
// one array per axis, found with SIMD lanes in T and confirmed in double.
//
//   x, y, z   coordinates of `n` entries, each array readable `Lanes<T>::count` entries past the
//             last one (padding far away, e.g. std::numeric_limits<T>::max())
//   runs      [begin[r], end[r]) for r < count; a lane past a run's end reads another entry or
//             the padding, which only adds real points (or nothing) to the search
// scan_nearest calls exact(s) for every entry s whose T squared distance is within rounding of
// the smallest one: a T squared distance (non-negative terms) is within a few ulps of the exact
// one, so the exact nearest entry, and every entry tied with it, is among them. Usually that is
// one call. Returns false (no call) when the runs hold no entry.
// GCC/Clang vector extensions: AVX when the build has it, SSE pairs otherwise.
#pragma once

#include <algorithm>
#include <cstring>
#include <limits>

namespace pm::geo::detail {

template <class T>
struct Lanes {
  typedef T type __attribute__((vector_size(32)));
  static constexpr int count = 32 / sizeof(T);
  static type splat(T v) {
    type r;
    for (int l = 0; l < count; ++l) r[l] = v;
    return r;
  }
  static type load(const T* p) {
    type r;
    std::memcpy(&r, p, sizeof r);
    return r;
  }
};

// Relative slack of the T filter (T rounding is ~6 ulps; float ulp 6e-8).
constexpr double nearest_filter_slack = 1e-5;

template <class T, class Exact>
bool scan_nearest(const T* x, const T* y, const T* z, int n, const int* begin, const int* end, int count,
                  const double* q, Exact&& exact) {
  using L = Lanes<T>;
  using V = typename L::type;
  using Mask = decltype(V{} < V{});  // per lane: all bits set when true, else 0
  constexpr int lanes = L::count;
  const V qx = L::splat(static_cast<T>(q[0])), qy = L::splat(static_cast<T>(q[1])), qz = L::splat(static_cast<T>(q[2]));
  auto squared = [&](int s) {
    const V dx = L::load(x + s) - qx, dy = L::load(y + s) - qy, dz = L::load(z + s) - qz;
    return dx * dx + dy * dy + dz * dz;
  };
  // Pass 1: per lane, the smallest T distance and where it is.
  V m = L::splat(std::numeric_limits<T>::infinity());
  Mask lane{}, at{};
  for (int l = 0; l < lanes; ++l) lane[l] = l;
  for (int r = 0; r < count; ++r)
    for (int s = begin[r]; s < end[r]; s += lanes) {
      const V d = squared(s);
      const Mask better = d < m;
      m = better ? d : m;
      at = better ? lane + s : at;
    }
  T m_min = m[0];
  for (int l = 1; l < lanes; ++l) m_min = std::min(m_min, m[l]);
  const T threshold = m_min * static_cast<T>(1 + nearest_filter_slack) + std::numeric_limits<T>::min();
  if (!(threshold < std::numeric_limits<T>::infinity())) return false;
  int examined = 0;
  for (int l = 0; l < lanes; ++l)
    if (m[l] <= threshold) exact(static_cast<int>(at[l])), ++examined;
  // Pass 2: count the entries within the threshold; only when some lane held more than its
  // minimum there (near ties, rare) are they all examined one by one.
  Mask within{};
  for (int r = 0; r < count; ++r)
    for (int s = begin[r]; s < end[r]; s += lanes) within -= squared(s) <= threshold;
  int passing = 0;
  for (int l = 0; l < lanes; ++l) passing += static_cast<int>(within[l]);
  if (passing != examined)
    for (int r = 0; r < count; ++r)
      for (int s = begin[r]; s < end[r]; s += lanes) {
        const V d = squared(s);
        for (int l = 0; l < lanes; ++l)
          if (d[l] <= threshold && s + l < n) exact(s + l);
      }
  return true;
}

}  // namespace pm::geo::detail
