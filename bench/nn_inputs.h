// Synthetic network inputs shared by the network benchmarks (bench_nn, bench_train_step):
// clouds of points on ellipsoids in the canonical frame with outward normals, one organ each.
#pragma once

#include <sys/resource.h>

#include "common/rng.h"
#include "nn/model/point_batch.h"

namespace pm::bench {

// Peak resident set of the process so far (getrusage ru_maxrss), MB.
inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// Appends cloud s: n points on the ellipsoid of semi-axes `axes` (random directions), outward
// unit normals, organ index `organ`.
inline void add_cloud(nn::Batch& b, int n, const Eigen::RowVector3d& axes, int organ, Rng& rng) {
  const int begin = static_cast<int>(b.points.rows());
  b.points.conservativeResize(begin + n, 3);
  b.normals.conservativeResize(begin + n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::RowVector3d d(rng.normal(), rng.normal(), rng.normal());
    d.normalize();
    b.points.row(begin + i) = d.cwiseProduct(axes);
    b.normals.row(begin + i) = d.cwiseQuotient(axes).normalized();
  }
  if (b.cloud_offsets.empty()) b.cloud_offsets.push_back(0);
  b.cloud_offsets.push_back(begin + n);
  b.organ.push_back(organ);
}

// Semi-axes of synthetic cloud s (one elongated, flattening ellipsoid per index).
inline Eigen::RowVector3d cloud_axes(int s) { return {1.0, 0.5 + 0.05 * s, 0.4 + 0.03 * s}; }

// `clouds` clouds of `points` points, cloud s on cloud_axes(s) with organ s % 4.
inline nn::Batch make_batch(int clouds, int points, Rng& rng) {
  nn::Batch b;
  for (int s = 0; s < clouds; ++s) add_cloud(b, points, cloud_axes(s), s % 4, rng);
  return b;
}

}  // namespace pm::bench
