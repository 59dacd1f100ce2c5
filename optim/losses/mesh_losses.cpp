#include "optim/losses/mesh_losses.h"

namespace pm::optim {

namespace ops = pm::ad;
using ad::Tensor;

template <class T>
Tensor<T> surface_points(const Tensor<T>& V, const MeshStructure& s, ad::IndexSpan face, const ad::Matrix<T>& bary) {
  if (static_cast<Eigen::Index>(face.size()) != bary.rows() || bary.cols() != 3)
    ad::throw_shape_error("surface_points", std::to_string(face.size()) + " faces for barycentric weights " +
                                                ad::shape_string(bary.rows(), bary.cols()));
  ad::Tape<T>& t = V.tape();
  Tensor<T> P;
  std::vector<int>& corner = t.scratch_ints(0);
  for (int k = 0; k < 3; ++k) {
    corner.resize(face.size());
    for (std::size_t i = 0; i < face.size(); ++i) corner[i] = s.corner[k][static_cast<std::size_t>(face[i])];
    // The gather copies the indices onto the tape before the next corner overwrites them.
    Tensor<T> term = ops::mul(ops::gather_rows(V, corner), t.constant(bary.col(k)));
    P = k == 0 ? term : ops::add(P, term);
  }
  return P;
}

template <class T>
Tensor<T> face_normals(const Tensor<T>& V, const MeshStructure& s) {
  const Tensor<T> a = ops::gather_rows(V, s.corner[0]);
  const Tensor<T> e1 = ops::sub(ops::gather_rows(V, s.corner[1]), a);
  const Tensor<T> e2 = ops::sub(ops::gather_rows(V, s.corner[2]), a);
  return ops::normalize_rows(ops::cross_rows(e1, e2));
}

template <class T>
Tensor<T> chamfer_loss(const Tensor<T>& P, const Tensor<T>& Q, ad::IndexSpan p_to_q, ad::IndexSpan q_to_p) {
  if (P.rows() == 0 || Q.rows() == 0) ad::throw_shape_error("chamfer_loss", "empty point set");
  if (static_cast<Eigen::Index>(p_to_q.size()) != P.rows() || static_cast<Eigen::Index>(q_to_p.size()) != Q.rows())
    ad::throw_shape_error("chamfer_loss", "one match per point is required");
  const Tensor<T> forward = ops::row_sum(ops::square(ops::sub(P, ops::gather_rows(Q, p_to_q))));
  const Tensor<T> backward = ops::row_sum(ops::square(ops::sub(Q, ops::gather_rows(P, q_to_p))));
  return ops::add(ops::mean(forward), ops::mean(backward));
}

template <class T>
Tensor<T> edge_loss(const Tensor<T>& V, const MeshStructure& s) {
  const Tensor<T> lengths = ops::row_norm(ops::sub(ops::gather_rows(V, s.edge_a), ops::gather_rows(V, s.edge_b)));
  return ops::mean(ops::square(ops::sub(lengths, ops::mean(lengths))));
}

template <class T>
Tensor<T> laplacian_loss(const Tensor<T>& V, const MeshStructure& s) {
  const Tensor<T> ring_mean = ops::segment_mean(ops::gather_rows(V, s.ring_neighbor), s.ring_vertex, s.num_vertices);
  return ops::mean(ops::row_sum(ops::square(ops::sub(V, ring_mean))));
}

template <class T>
Tensor<T> normal_loss(const Tensor<T>& V, const MeshStructure& s, const ad::Matrix<T>& target_normals) {
  if (target_normals.rows() != s.F.rows() || target_normals.cols() != 3)
    ad::throw_shape_error("normal_loss", "expected one target normal per face");
  const Tensor<T> n = face_normals(V, s);
  return ops::rsub(T(1), ops::mean(ops::row_dot(n, V.tape().constant(target_normals))));
}

template <class T>
Tensor<T> normal_consistency_loss(const Tensor<T>& V, const MeshStructure& s) {
  const Tensor<T> n = face_normals(V, s);
  return ops::rsub(T(1), ops::mean(ops::row_dot(ops::gather_rows(n, s.face_pair_a), ops::gather_rows(n, s.face_pair_b))));
}

#define PM_INSTANTIATE(T)                                                                                 \
  template Tensor<T> surface_points(const Tensor<T>&, const MeshStructure&, ad::IndexSpan, const ad::Matrix<T>&); \
  template Tensor<T> face_normals(const Tensor<T>&, const MeshStructure&);                                \
  template Tensor<T> chamfer_loss(const Tensor<T>&, const Tensor<T>&, ad::IndexSpan, ad::IndexSpan);      \
  template Tensor<T> edge_loss(const Tensor<T>&, const MeshStructure&);                                   \
  template Tensor<T> laplacian_loss(const Tensor<T>&, const MeshStructure&);                              \
  template Tensor<T> normal_loss(const Tensor<T>&, const MeshStructure&, const ad::Matrix<T>&);           \
  template Tensor<T> normal_consistency_loss(const Tensor<T>&, const MeshStructure&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::optim
