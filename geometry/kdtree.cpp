#include "geometry/kdtree.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nanoflann.hpp>

#include "common/error.h"
#include "common/parallel.h"

namespace pm::geo {
namespace {

// nanoflann's three-method dataset adaptor over the caller's matrix.
template <class Scalar>
struct MatrixAdaptor {
  const typename KdTreeT<Scalar>::Points* points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points->rows()); }
  Scalar kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d)); }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

// (distance, index) order: the lowest index wins a tie.
template <class Scalar>
bool closer(Scalar d1, int i1, Scalar d2, int i2) { return d1 < d2 || (d1 == d2 && i1 < i2); }

// Result sets that keep ties. nanoflann only offers a point when dist < worstDist(), so they
// report the next representable value above their current worst: equal distances still arrive,
// and the (distance, index) order decides.
template <class Scalar>
class NearestResult {
public:
  bool full() const { return index_ >= 0; }
  std::size_t size() const { return full() ? 1 : 0; }
  Scalar worstDist() const { return worst_; }
  bool addPoint(Scalar dist, std::size_t index) {
    const int i = static_cast<int>(index);
    if (!full() || closer(dist, i, best_, index_)) {
      best_ = dist, index_ = i;
      worst_ = std::nextafter(best_, std::numeric_limits<Scalar>::infinity());
    }
    return true;
  }
  int index_ = -1;
  Scalar best_ = std::numeric_limits<Scalar>::infinity();
  Scalar worst_ = std::numeric_limits<Scalar>::infinity();
};

template <class Scalar>
class KnnResult {
public:
  KnnResult(int k, int* index, Scalar* dist) : k_(k), index_(index), dist_(dist) {}
  bool full() const { return count_ == k_; }
  std::size_t size() const { return static_cast<std::size_t>(count_); }
  Scalar worstDist() const { return worst_; }
  // Insertion into the sorted list (k is small).
  bool addPoint(Scalar dist, std::size_t index) {
    const int id = static_cast<int>(index);
    if (full() && !closer(dist, id, dist_[k_ - 1], index_[k_ - 1])) return true;
    int j = full() ? k_ - 1 : count_++;
    while (j > 0 && closer(dist, id, dist_[j - 1], index_[j - 1])) {
      dist_[j] = dist_[j - 1];
      index_[j] = index_[j - 1];
      --j;
    }
    dist_[j] = dist;
    index_[j] = id;
    if (full()) worst_ = std::nextafter(dist_[k_ - 1], std::numeric_limits<Scalar>::infinity());
    return true;
  }

private:
  int k_;
  int count_ = 0;
  Scalar worst_ = std::numeric_limits<Scalar>::infinity();
  int* index_;
  Scalar* dist_;
};

}  // namespace

template <class Scalar>
struct KdTreeT<Scalar>::Impl {
  using Adaptor = MatrixAdaptor<Scalar>;
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<Scalar, Adaptor, Scalar>, Adaptor, 3>;

  // Leaf size 16: fastest of 6 / 10 / 16 / 24 for build + 5000 1-NN over 5000 points.
  explicit Impl(const Points* points)
      : adaptor{points}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}

  void check_query(int k) const {
    if (adaptor.points->rows() == 0) throw InputError("KdTree: query of an empty point set");
    if (k < 1 || k > adaptor.points->rows())
      throw InputError("KdTree: k must be in [1, " + std::to_string(adaptor.points->rows()) + "], got " + std::to_string(k));
  }
  Neighbor nearest(const Scalar* q) const {
    NearestResult<Scalar> result;
    index.findNeighbors(result, q, nanoflann::SearchParams());
    PELVIMESH_ASSERT(result.full());
    return {result.index_, result.best_};
  }
  void knn(const Scalar* q, int k, int* idx, Scalar* dist) const {
    KnnResult<Scalar> result(k, idx, dist);
    index.findNeighbors(result, q, nanoflann::SearchParams());
    PELVIMESH_ASSERT(result.full());
  }

  Adaptor adaptor;
  Index index;
};

template <class Scalar>
KdTreeT<Scalar>::KdTreeT(const Points& points) : impl_(std::make_unique<Impl>(&points)) {}

template <class Scalar>
KdTreeT<Scalar>::~KdTreeT() = default;
// Impl lives on the heap, so nanoflann's reference to its adaptor survives a move.
template <class Scalar>
KdTreeT<Scalar>::KdTreeT(KdTreeT&&) noexcept = default;
template <class Scalar>
KdTreeT<Scalar>& KdTreeT<Scalar>::operator=(KdTreeT&&) noexcept = default;

template <class Scalar>
void KdTreeT<Scalar>::rebuild() { impl_->index.buildIndex(); }

template <class Scalar>
Eigen::Index KdTreeT<Scalar>::size() const { return impl_->adaptor.points->rows(); }

template <class Scalar>
typename KdTreeT<Scalar>::Neighbor KdTreeT<Scalar>::nearest(const Point& query) const {
  impl_->check_query(1);
  return impl_->nearest(query.data());
}

template <class Scalar>
typename KdTreeT<Scalar>::Neighbors KdTreeT<Scalar>::knn(const Point& query, int k) const {
  impl_->check_query(k);
  Neighbors out;
  out.index.resize(k);
  out.sqdist.resize(k);
  impl_->knn(query.data(), k, out.index.data(), out.sqdist.data());
  return out;
}

template <class Scalar>
typename KdTreeT<Scalar>::BatchNearest KdTreeT<Scalar>::nearest_all(const Points& queries) const {
  impl_->check_query(1);
  BatchNearest out;
  out.index.resize(queries.rows());
  out.sqdist.resize(queries.rows());
  pm::parallel_for(queries.rows(), 512, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t q = begin; q < end; ++q) {
      const Neighbor n = impl_->nearest(queries.row(q).data());
      out.index(q) = n.index;
      out.sqdist(q) = n.sqdist;
    }
  });
  return out;
}

template <class Scalar>
typename KdTreeT<Scalar>::BatchKnn KdTreeT<Scalar>::knn_all(const Points& queries, int k) const {
  impl_->check_query(k);
  BatchKnn out;
  out.index.resize(queries.rows(), k);
  out.sqdist.resize(queries.rows(), k);
  pm::parallel_for(queries.rows(), 256, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t q = begin; q < end; ++q) impl_->knn(queries.row(q).data(), k, out.index.row(q).data(), out.sqdist.row(q).data());
  });
  return out;
}

template class KdTreeT<double>;
template class KdTreeT<float>;

}  // namespace pm::geo
