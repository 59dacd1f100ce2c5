// Nearest-neighbour queries over a 3-D point set: the one wrapper of nanoflann (STYLE.md habit 9).
//
//   points  #P x 3 (row-major, double or float). The tree keeps a pointer to the caller's matrix,
//           which must outlive it; after the caller moves the points (or resizes the matrix),
//           call rebuild().
//   Squared Euclidean distances, computed as dx*dx + dy*dy + dz*dz in the point type.
//   Ties: among points at exactly the same squared distance, the lowest index wins (k-NN lists
//   are sorted by (distance, index)), so results do not depend on the tree layout.
//   Batch queries run in parallel over query rows (pm::parallel_for), each row written by one
//   task, so they are deterministic for any thread count.
// Throws InputError on a query of an empty tree, or k outside [1, #P].
#pragma once

#include <memory>

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace pm::geo {

template <class Scalar>
class KdTreeT {
public:
  using Points = Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using Point = Eigen::Matrix<Scalar, 1, 3>;
  using Distances = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using IndexMatrix = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using DistanceMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  struct Neighbor {
    int index = -1;
    Scalar sqdist = 0;
  };
  struct Neighbors {  // sorted by (sqdist, index)
    Eigen::VectorXi index;
    Distances sqdist;
  };
  struct BatchNearest {  // one row per query
    Eigen::VectorXi index;
    Distances sqdist;
  };
  struct BatchKnn {  // #Q x k, each row sorted by (sqdist, index)
    IndexMatrix index;
    DistanceMatrix sqdist;
  };

  explicit KdTreeT(const Points& points);
  ~KdTreeT();
  KdTreeT(KdTreeT&&) noexcept;
  KdTreeT& operator=(KdTreeT&&) noexcept;
  KdTreeT(const KdTreeT&) = delete;
  KdTreeT& operator=(const KdTreeT&) = delete;

  void rebuild();
  Eigen::Index size() const;

  Neighbor nearest(const Point& query) const;
  Neighbors knn(const Point& query, int k) const;
  BatchNearest nearest_all(const Points& queries) const;
  BatchKnn knn_all(const Points& queries, int k) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

using KdTree = KdTreeT<double>;   // over MatX3d
using KdTreeF = KdTreeT<float>;   // over MatX3f

extern template class KdTreeT<double>;
extern template class KdTreeT<float>;

}  // namespace pm::geo
