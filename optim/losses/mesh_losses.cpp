#include "optim/losses/mesh_losses.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "common/error.h"

namespace pm::optim {

using ad::Index;
using ad::Matrix;
using ad::Node;
using ad::Tape;
using ad::Tensor;

namespace {

template <class T>
using Vec3 = Eigen::Matrix<T, 1, 3>;

// Row i of a row-major #x3 matrix, read and accumulated in place.
template <class T>
Eigen::Map<const Vec3<T>> row3(const Matrix<T>& M, Index i) { return Eigen::Map<const Vec3<T>>(M.data() + 3 * i); }
template <class T>
Eigen::Map<Vec3<T>> row3(Matrix<T>& M, Index i) { return Eigen::Map<Vec3<T>>(M.data() + 3 * i); }

// Same divisor floor as ad::normalize_rows: a degenerate face's normal is its cross / eps.
template <class T>
constexpr T normal_eps = T(1e-12);

// The unit normal of face (a, b, c) by the right-hand rule: n = m / s, m = (b - a) x (c - a),
// s = max(|m|, eps).
template <class T>
struct FaceNormal {
  Vec3<T> e1, e2, n;
  T s;
  FaceNormal(const Matrix<T>& V, const int* corner) {
    const Vec3<T> a = row3(V, corner[0]);
    e1 = row3(V, corner[1]) - a;
    e2 = row3(V, corner[2]) - a;
    const Vec3<T> m = e1.cross(e2);
    s = std::max(m.norm(), normal_eps<T>);
    n = m / s;
  }
  // Adds the gradient of <G, n> to the three corners' rows of gV:
  //   dn = (dm - n <n, dm>) / s (dm / eps on the degenerate branch);
  //   <Gm, de1 x e2 + e1 x de2> = <de1, e2 x Gm> + <de2, Gm x e1>;  da = -(de1 + de2).
  void backward(const Vec3<T>& G, const int* corner, Matrix<T>& gV) const {
    const Vec3<T> Gm = s > normal_eps<T> ? Vec3<T>((G - n * n.dot(G)) / s) : Vec3<T>(G / s);
    const Vec3<T> g1 = e2.cross(Gm), g2 = Gm.cross(e1);
    row3(gV, corner[0]) -= g1 + g2;
    row3(gV, corner[1]) += g1;
    row3(gV, corner[2]) += g2;
  }
};

template <class T>
void check_positions(const char* op, const Matrix<T>& X, const MeshStructure& s) {
  if (X.rows() != s.num_vertices || X.cols() != 3)
    ad::throw_shape_error(op, "expected " + std::to_string(s.num_vertices) + " x 3 vertices, got " +
                                  ad::shape_string(X.rows(), X.cols()));
}

template <class T>
void check_vertices(const char* op, const Tensor<T>& V, const MeshStructure& s) {
  check_positions(op, V.value(), s);
}

void check_indices(const char* op, ad::IndexSpan index, Index range) {
  for (std::size_t i = 0; i < index.size(); ++i)
    if (index[i] < 0 || index[i] >= range)
      ad::throw_shape_error(op, "index " + std::to_string(index[i]) + " at position " + std::to_string(i) +
                                    " outside [0, " + std::to_string(range) + ")");
}

// F as one flat span of 3 #F corner indices (F is row-major).
ad::IndexSpan corners(const MeshStructure& s) { return {s.F.data(), static_cast<std::size_t>(3 * s.F.rows())}; }

}  // namespace

// P_s = sum_k w_sk V[c_sk]  ->  gV[c_sk] += w_sk gP_s. The node keeps the 3 corner vertices of
// every sample (int slot 0) and the weights (saved).
template <class T>
Tensor<T> surface_points(const Tensor<T>& V, const MeshStructure& s, ad::IndexSpan face, const Matrix<T>& bary) {
  if (static_cast<Index>(face.size()) != bary.rows() || bary.cols() != 3)
    ad::throw_shape_error("surface_points", std::to_string(face.size()) + " faces for barycentric weights " +
                                                ad::shape_string(bary.rows(), bary.cols()));
  check_vertices("surface_points", V, s);
  check_indices("surface_points", face, s.F.rows());
  Tape<T>& t = V.tape();
  const Index n_samples = bary.rows();
  Node<T>& n = t.push("surface_points", {V}, n_samples, 3);
  std::vector<int>& corner = t.scratch_ints(0);
  corner.resize(3 * face.size());
  const Matrix<T>& X = t.value(V);
  for (Index i = 0; i < n_samples; ++i) {
    const int* c = s.F.row(face[static_cast<std::size_t>(i)]).data();
    std::copy(c, c + 3, corner.begin() + 3 * i);
    row3(n.value, i) = bary(i, 0) * row3(X, c[0]) + bary(i, 1) * row3(X, c[1]) + bary(i, 2) * row3(X, c[2]);
  }
  t.store_ints(n, 0, corner);
  n.saved = bary;
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const auto c = t.ints(n, 0);
    Matrix<T>& gV = t.grad(n.in[0]);
    for (Index i = 0; i < n.value.rows(); ++i)
      for (int k = 0; k < 3; ++k) row3(gV, c[static_cast<std::size_t>(3 * i + k)]) += n.saved(i, k) * row3(n.grad, i);
  });
}

// n_f = m_f / max(|m_f|, eps), m_f = (v1 - v0) x (v2 - v0); backward through FaceNormal.
template <class T>
Tensor<T> face_normals(const Tensor<T>& V, const MeshStructure& s) {
  check_vertices("face_normals", V, s);
  Tape<T>& t = V.tape();
  Node<T>& n = t.push("face_normals", {V}, s.F.rows(), 3);
  const Matrix<T>& X = t.value(V);
  for (Index f = 0; f < s.F.rows(); ++f) row3(n.value, f) = FaceNormal<T>(X, s.F.row(f).data()).n;
  t.store_ints(n, 0, corners(s));
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& X = t.value(n.in[0]);
    const int* c = t.ints(n, 0).data();
    Matrix<T>& gV = t.grad(n.in[0]);
    for (Index f = 0; f < n.value.rows(); ++f) FaceNormal<T>(X, c + 3 * f).backward(row3(n.grad, f), c + 3 * f, gV);
  });
}

// L = 1/|P| sum_i |P_i - Q_m(i)|^2 + 1/|R| sum_j |R_j - P_m'(j)|^2; with r = P_i - Q_m(i):
// gP_i += 2 g r / |P|, gQ_m(i) -= 2 g r / |P| (and symmetrically for the second sum).
template <class T>
Tensor<T> chamfer_loss(const Tensor<T>& P, const Tensor<T>& Q, const Tensor<T>& R, ad::IndexSpan p_to_q,
                       ad::IndexSpan r_to_p) {
  if (P.rows() == 0 || Q.rows() == 0 || R.rows() == 0) ad::throw_shape_error("chamfer_loss", "empty point set");
  if (P.cols() != 3 || Q.cols() != 3 || R.cols() != 3)
    ad::throw_shape_error("chamfer_loss", "expected #x3 point sets, got " + P.shape() + ", " + Q.shape() + " and " + R.shape());
  if (static_cast<Index>(p_to_q.size()) != P.rows() || static_cast<Index>(r_to_p.size()) != R.rows())
    ad::throw_shape_error("chamfer_loss", "one match per point is required");
  check_indices("chamfer_loss", p_to_q, Q.rows());
  check_indices("chamfer_loss", r_to_p, P.rows());
  Tape<T>& t = P.tape();
  Node<T>& n = t.push("chamfer_loss", {P, Q, R}, 1, 1);
  const Matrix<T>& A = t.value(P);
  const Matrix<T>& B = t.value(Q);
  const Matrix<T>& C = t.value(R);
  // One direction's mean squared distance, accumulated in double in index order.
  auto mean_squared = [](const Matrix<T>& from, const Matrix<T>& to, ad::IndexSpan match) {
    double total = 0;
    for (Index i = 0; i < from.rows(); ++i)
      total += static_cast<double>((row3(from, i) - row3(to, match[static_cast<std::size_t>(i)])).squaredNorm());
    return total / static_cast<double>(from.rows());
  };
  n.value(0, 0) = static_cast<T>(mean_squared(A, B, p_to_q) + mean_squared(C, A, r_to_p));
  t.store_ints(n, 0, p_to_q);
  t.store_ints(n, 1, r_to_p);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& A = t.value(n.in[0]);
    const Matrix<T>& B = t.value(n.in[1]);
    const Matrix<T>& C = t.value(n.in[2]);
    Matrix<T>* gA = t.grad_if(n.in[0]);
    Matrix<T>* gB = t.grad_if(n.in[1]);
    Matrix<T>* gC = t.grad_if(n.in[2]);
    auto direction = [&](const Matrix<T>& from, const Matrix<T>& to, ad::IndexSpan match, Matrix<T>* g_from,
                         Matrix<T>* g_to) {
      const T scale = 2 * n.grad(0, 0) / static_cast<T>(from.rows());
      for (Index i = 0; i < from.rows(); ++i) {
        const int j = match[static_cast<std::size_t>(i)];
        const Vec3<T> r = scale * (row3(from, i) - row3(to, j));
        if (g_from) row3(*g_from, i) += r;
        if (g_to) row3(*g_to, j) -= r;
      }
    };
    direction(A, B, t.ints(n, 0), gA, gB);
    direction(C, A, t.ints(n, 1), gC, gA);
  });
}

template <class T>
Tensor<T> chamfer_loss(const Tensor<T>& P, const Tensor<T>& Q, ad::IndexSpan p_to_q, ad::IndexSpan q_to_p) {
  return chamfer_loss(P, Q, Q, p_to_q, q_to_p);
}

namespace {

// A scalar term of V as one node: its kernel computes the value and dL/dV (into n.saved);
// backward scales dL/dV by the incoming gradient.
template <class T>
Tensor<T> record_scaled_gradient(Node<T>& n, Tape<T>& t) {
  return t.record(n, [](Tape<T>& t, const Node<T>& n) { t.grad(n.in[0]) += n.grad(0, 0) * n.saved; });
}

// The tape op of a scalar term: value and dL/dV from kernel(positions, gradient or null).
template <class T, class Kernel>
Tensor<T> term_op(const char* op, const Tensor<T>& V, const MeshStructure& s, Kernel&& kernel) {
  check_vertices(op, V, s);
  Node<T>& n = V.tape().push(op, {V}, 1, 1);
  n.value(0, 0) = kernel(V.value(), n.needs_grad ? &n.saved : nullptr);
  return record_scaled_gradient(n, V.tape());
}

}  // namespace

template <class T>
Tensor<T> record_term(const char* op, const Tensor<T>& V, T value, Matrix<T>& gradient) {
  Node<T>& n = V.tape().push(op, {V}, 1, 1);
  n.value(0, 0) = value;
  if (n.needs_grad) {
    if (gradient.rows() != V.rows() || gradient.cols() != V.cols())
      ad::throw_shape_error(op, "gradient " + ad::shape_string(gradient.rows(), gradient.cols()) + " for vertices " + V.shape());
    n.saved.swap(gradient);
  }
  return record_scaled_gradient(n, V.tape());
}

// l_e = |V_a - V_b|, m = mean l, L = mean (l - m)^2:
// dL/dl_e = 2/E (l_e - m) - 2/E^2 sum_k (l_k - m) (the second sum is ~0, kept for exactness);
// d l_e = <(V_a - V_b) / l_e, dV_a - dV_b> (0 at l_e = 0, as ad::row_norm).
template <class T>
T edge_term(const Matrix<T>& X, const MeshStructure& s, Matrix<T>* gradient) {
  check_positions("edge_loss", X, s);
  const std::size_t E = s.edge_a.size();
  std::vector<T> length(E);
  double total = 0;
  for (std::size_t e = 0; e < E; ++e) {
    length[e] = (row3(X, s.edge_a[e]) - row3(X, s.edge_b[e])).norm();
    total += static_cast<double>(length[e]);
  }
  const T mean = static_cast<T>(total / static_cast<double>(E));
  double loss = 0, deviation = 0;
  for (std::size_t e = 0; e < E; ++e) {
    const double d = static_cast<double>(length[e] - mean);
    loss += d * d;
    deviation += d;
  }
  if (gradient) {
    gradient->setZero(X.rows(), 3);
    const T mean_deviation = static_cast<T>(deviation / static_cast<double>(E));
    const T scale = T(2) / static_cast<T>(E);
    for (std::size_t e = 0; e < E; ++e) {
      const T l = length[e];
      if (!(l > 0)) continue;
      const int a = s.edge_a[e], b = s.edge_b[e];
      const Vec3<T> g = (scale * (l - mean - mean_deviation) / l) * (row3(X, a) - row3(X, b));
      row3(*gradient, a) += g;
      row3(*gradient, b) -= g;
    }
  }
  return static_cast<T>(loss / static_cast<double>(E));
}

template <class T>
Tensor<T> edge_loss(const Tensor<T>& V, const MeshStructure& s) {
  return term_op("edge_loss", V, s, [&](const Matrix<T>& X, Matrix<T>* g) { return edge_term(X, s, g); });
}

// d_i = V_i - 1/|N_i| sum_{j in N_i} V_j (d_i = V_i for an isolated vertex), L = mean |d_i|^2:
// dL/dV_i += 2 d_i / #V, dL/dV_j -= 2 d_i / (#V |N_i|).
template <class T>
T laplacian_term(const Matrix<T>& X, const MeshStructure& s, Matrix<T>* gradient) {
  check_positions("laplacian_loss", X, s);
  const Index nv = s.num_vertices;
  PELVIMESH_ASSERT(static_cast<Index>(s.ring_offset.size()) == nv + 1);
  if (gradient) gradient->setZero(nv, 3);
  const T scale = T(2) / static_cast<T>(nv);
  double total = 0;
  for (Index i = 0; i < nv; ++i) {
    const int k0 = s.ring_offset[static_cast<std::size_t>(i)], k1 = s.ring_offset[static_cast<std::size_t>(i) + 1];
    Vec3<T> ring = Vec3<T>::Zero();
    for (int k = k0; k < k1; ++k) ring += row3(X, s.ring_neighbor[static_cast<std::size_t>(k)]);
    if (k1 > k0) ring /= static_cast<T>(k1 - k0);
    const Vec3<T> d = row3(X, i) - ring;
    total += static_cast<double>(d.squaredNorm());
    if (!gradient) continue;
    const Vec3<T> g = scale * d;
    row3(*gradient, i) += g;
    if (k1 == k0) continue;
    const Vec3<T> share = g / static_cast<T>(k1 - k0);
    for (int k = k0; k < k1; ++k) row3(*gradient, s.ring_neighbor[static_cast<std::size_t>(k)]) -= share;
  }
  return static_cast<T>(total / static_cast<double>(nv));
}

template <class T>
Tensor<T> laplacian_loss(const Tensor<T>& V, const MeshStructure& s) {
  return term_op("laplacian_loss", V, s, [&](const Matrix<T>& X, Matrix<T>* g) { return laplacian_term(X, s, g); });
}

// L = 1/E sum_e |V_a - V_b|^2  ->  dL/dV_a += 2 (V_a - V_b) / E, dL/dV_b -= the same.
template <class T>
T edge_length_term(const Matrix<T>& X, const MeshStructure& s, Matrix<T>* gradient) {
  check_positions("edge_length_loss", X, s);
  const std::size_t E = s.edge_a.size();
  if (gradient) gradient->setZero(X.rows(), 3);
  const T scale = T(2) / static_cast<T>(E);
  double total = 0;
  for (std::size_t e = 0; e < E; ++e) {
    const int a = s.edge_a[e], b = s.edge_b[e];
    const Vec3<T> d = row3(X, a) - row3(X, b);
    total += static_cast<double>(d.squaredNorm());
    if (!gradient) continue;
    row3(*gradient, a) += scale * d;
    row3(*gradient, b) -= scale * d;
  }
  return static_cast<T>(total / static_cast<double>(E));
}

template <class T>
Tensor<T> edge_length_loss(const Tensor<T>& V, const MeshStructure& s) {
  return term_op("edge_length_loss", V, s, [&](const Matrix<T>& X, Matrix<T>* g) { return edge_length_term(X, s, g); });
}

// d_i as in laplacian_term, L = mean |d_i|: dL/dd_i = d_i / (|d_i| #V) (0 at d_i = 0), then
// dL/dV_i += dL/dd_i, dL/dV_j -= dL/dd_i / |N_i|.
template <class T>
T laplacian_norm_term(const Matrix<T>& X, const MeshStructure& s, Matrix<T>* gradient) {
  check_positions("laplacian_norm_loss", X, s);
  const Index nv = s.num_vertices;
  PELVIMESH_ASSERT(static_cast<Index>(s.ring_offset.size()) == nv + 1);
  if (gradient) gradient->setZero(nv, 3);
  const T scale = T(1) / static_cast<T>(nv);
  double total = 0;
  for (Index i = 0; i < nv; ++i) {
    const int k0 = s.ring_offset[static_cast<std::size_t>(i)], k1 = s.ring_offset[static_cast<std::size_t>(i) + 1];
    Vec3<T> ring = Vec3<T>::Zero();
    for (int k = k0; k < k1; ++k) ring += row3(X, s.ring_neighbor[static_cast<std::size_t>(k)]);
    if (k1 > k0) ring /= static_cast<T>(k1 - k0);
    const Vec3<T> d = row3(X, i) - ring;
    const T length = d.norm();
    total += static_cast<double>(length);
    if (!gradient || !(length > 0)) continue;
    const Vec3<T> g = (scale / length) * d;
    row3(*gradient, i) += g;
    if (k1 == k0) continue;
    const Vec3<T> share = g / static_cast<T>(k1 - k0);
    for (int k = k0; k < k1; ++k) row3(*gradient, s.ring_neighbor[static_cast<std::size_t>(k)]) -= share;
  }
  return static_cast<T>(total / static_cast<double>(nv));
}

template <class T>
Tensor<T> laplacian_norm_loss(const Tensor<T>& V, const MeshStructure& s) {
  return term_op("laplacian_norm_loss", V, s, [&](const Matrix<T>& X, Matrix<T>* g) { return laplacian_norm_term(X, s, g); });
}

// L = 1 - 1/#F sum_f <n_f, t_f>  ->  dL/dn_f = -t_f / #F, then through FaceNormal.
template <class T>
T normal_term(const Matrix<T>& X, const MeshStructure& s, const Matrix<T>& target_normals, Matrix<T>* gradient) {
  if (target_normals.rows() != s.F.rows() || target_normals.cols() != 3)
    ad::throw_shape_error("normal_loss", "expected one target normal per face");
  check_positions("normal_loss", X, s);
  if (gradient) gradient->setZero(X.rows(), 3);
  const T scale = T(-1) / static_cast<T>(s.F.rows());
  double total = 0;
  for (Index f = 0; f < s.F.rows(); ++f) {
    const int* corner = s.F.row(f).data();
    const FaceNormal<T> normal(X, corner);
    total += static_cast<double>(normal.n.dot(row3(target_normals, f)));
    if (gradient) normal.backward(scale * row3(target_normals, f), corner, *gradient);
  }
  return static_cast<T>(1.0 - total / static_cast<double>(s.F.rows()));
}

template <class T>
Tensor<T> normal_loss(const Tensor<T>& V, const MeshStructure& s, const Matrix<T>& target_normals) {
  if (target_normals.rows() != s.F.rows() || target_normals.cols() != 3)
    ad::throw_shape_error("normal_loss", "expected one target normal per face");
  return term_op("normal_loss", V, s, [&](const Matrix<T>& X, Matrix<T>* g) { return normal_term(X, s, target_normals, g); });
}

// L = 1 - 1/#P sum_(f,g) <n_f, n_g> over the face pairs of interior edges (0 when there are
// none): dL/dn_f = -1/#P sum of the partner normals of f, then through FaceNormal.
template <class T>
T normal_consistency_term(const Matrix<T>& X, const MeshStructure& s, Matrix<T>* gradient) {
  check_positions("normal_consistency_loss", X, s);
  const Index nf = s.F.rows();
  Matrix<T> normals(nf, 3);
  for (Index f = 0; f < nf; ++f) row3(normals, f) = FaceNormal<T>(X, s.F.row(f).data()).n;
  const std::size_t pairs = s.face_pair_a.size();
  double total = 0;
  for (std::size_t k = 0; k < pairs; ++k)
    total += static_cast<double>(row3(normals, s.face_pair_a[k]).dot(row3(normals, s.face_pair_b[k])));
  if (gradient) {
    gradient->setZero(X.rows(), 3);
    if (pairs > 0) {
      const T scale = T(-1) / static_cast<T>(pairs);
      Matrix<T> G = Matrix<T>::Zero(nf, 3);  // dL/dn per face
      for (std::size_t k = 0; k < pairs; ++k) {
        row3(G, s.face_pair_a[k]) += scale * row3(normals, s.face_pair_b[k]);
        row3(G, s.face_pair_b[k]) += scale * row3(normals, s.face_pair_a[k]);
      }
      for (Index f = 0; f < nf; ++f) {
        const int* corner = s.F.row(f).data();
        FaceNormal<T>(X, corner).backward(row3(G, f), corner, *gradient);
      }
    }
  }
  return pairs == 0 ? T(0) : static_cast<T>(1.0 - total / static_cast<double>(pairs));
}

template <class T>
Tensor<T> normal_consistency_loss(const Tensor<T>& V, const MeshStructure& s) {
  return term_op("normal_consistency_loss", V, s, [&](const Matrix<T>& X, Matrix<T>* g) { return normal_consistency_term(X, s, g); });
}

#define PM_INSTANTIATE(T)                                                                                 \
  template Tensor<T> surface_points(const Tensor<T>&, const MeshStructure&, ad::IndexSpan, const Matrix<T>&); \
  template Tensor<T> face_normals(const Tensor<T>&, const MeshStructure&);                                \
  template Tensor<T> chamfer_loss(const Tensor<T>&, const Tensor<T>&, ad::IndexSpan, ad::IndexSpan);      \
  template Tensor<T> chamfer_loss(const Tensor<T>&, const Tensor<T>&, const Tensor<T>&, ad::IndexSpan,     \
                                  ad::IndexSpan);                                                          \
  template Tensor<T> edge_loss(const Tensor<T>&, const MeshStructure&);                                   \
  template Tensor<T> laplacian_loss(const Tensor<T>&, const MeshStructure&);                              \
  template Tensor<T> edge_length_loss(const Tensor<T>&, const MeshStructure&);                            \
  template Tensor<T> laplacian_norm_loss(const Tensor<T>&, const MeshStructure&);                         \
  template T edge_length_term(const Matrix<T>&, const MeshStructure&, Matrix<T>*);                        \
  template T laplacian_norm_term(const Matrix<T>&, const MeshStructure&, Matrix<T>*);                     \
  template Tensor<T> normal_loss(const Tensor<T>&, const MeshStructure&, const Matrix<T>&);               \
  template Tensor<T> normal_consistency_loss(const Tensor<T>&, const MeshStructure&);                     \
  template T edge_term(const Matrix<T>&, const MeshStructure&, Matrix<T>*);                               \
  template T laplacian_term(const Matrix<T>&, const MeshStructure&, Matrix<T>*);                          \
  template T normal_term(const Matrix<T>&, const MeshStructure&, const Matrix<T>&, Matrix<T>*);           \
  template T normal_consistency_term(const Matrix<T>&, const MeshStructure&, Matrix<T>*);                 \
  template Tensor<T> record_term(const char*, const Tensor<T>&, T, Matrix<T>&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::optim
