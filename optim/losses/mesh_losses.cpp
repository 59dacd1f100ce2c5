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
void check_vertices(const char* op, const Tensor<T>& V, const MeshStructure& s) {
  if (V.rows() != s.num_vertices || V.cols() != 3)
    ad::throw_shape_error(op, "expected " + std::to_string(s.num_vertices) + " x 3 vertices, got " + V.shape());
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

// L = 1/|P| sum_i |P_i - Q_m(i)|^2 + 1/|Q| sum_j |Q_j - P_m'(j)|^2; with r = P_i - Q_m(i):
// gP_i += 2 g r / |P|, gQ_m(i) -= 2 g r / |P| (and symmetrically for the second sum).
template <class T>
Tensor<T> chamfer_loss(const Tensor<T>& P, const Tensor<T>& Q, ad::IndexSpan p_to_q, ad::IndexSpan q_to_p) {
  if (P.rows() == 0 || Q.rows() == 0) ad::throw_shape_error("chamfer_loss", "empty point set");
  if (P.cols() != 3 || Q.cols() != 3) ad::throw_shape_error("chamfer_loss", "expected #x3 point sets, got " + P.shape() + " and " + Q.shape());
  if (static_cast<Index>(p_to_q.size()) != P.rows() || static_cast<Index>(q_to_p.size()) != Q.rows())
    ad::throw_shape_error("chamfer_loss", "one match per point is required");
  check_indices("chamfer_loss", p_to_q, Q.rows());
  check_indices("chamfer_loss", q_to_p, P.rows());
  Tape<T>& t = P.tape();
  Node<T>& n = t.push("chamfer_loss", {P, Q}, 1, 1);
  const Matrix<T>& A = t.value(P);
  const Matrix<T>& B = t.value(Q);
  // One direction's mean squared distance, accumulated in double in index order.
  auto mean_squared = [](const Matrix<T>& from, const Matrix<T>& to, ad::IndexSpan match) {
    double total = 0;
    for (Index i = 0; i < from.rows(); ++i)
      total += static_cast<double>((row3(from, i) - row3(to, match[static_cast<std::size_t>(i)])).squaredNorm());
    return total / static_cast<double>(from.rows());
  };
  n.value(0, 0) = static_cast<T>(mean_squared(A, B, p_to_q) + mean_squared(B, A, q_to_p));
  t.store_ints(n, 0, p_to_q);
  t.store_ints(n, 1, q_to_p);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& A = t.value(n.in[0]);
    const Matrix<T>& B = t.value(n.in[1]);
    Matrix<T>* gA = t.grad_if(n.in[0]);
    Matrix<T>* gB = t.grad_if(n.in[1]);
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
    direction(B, A, t.ints(n, 1), gB, gA);
  });
}

// l_e = |V_a - V_b|, m = mean l, L = mean (l - m)^2:
// dL/dl_e = 2/E (l_e - m) - 2/E^2 sum_k (l_k - m) (the second sum is ~0, kept for exactness);
// d l_e = <(V_a - V_b) / l_e, dV_a - dV_b> (0 at l_e = 0, as ad::row_norm).
template <class T>
Tensor<T> edge_loss(const Tensor<T>& V, const MeshStructure& s) {
  check_vertices("edge_loss", V, s);
  Tape<T>& t = V.tape();
  const Index E = static_cast<Index>(s.edge_a.size());
  Node<T>& n = t.push("edge_loss", {V}, 1, 1);
  const Matrix<T>& X = t.value(V);
  n.saved.resize(E, 1);
  double total = 0;
  for (Index e = 0; e < E; ++e) {
    n.saved(e, 0) = (row3(X, s.edge_a[static_cast<std::size_t>(e)]) - row3(X, s.edge_b[static_cast<std::size_t>(e)])).norm();
    total += static_cast<double>(n.saved(e, 0));
  }
  const T mean = static_cast<T>(total / static_cast<double>(E));
  double loss = 0, deviation = 0;
  for (Index e = 0; e < E; ++e) {
    const double d = static_cast<double>(n.saved(e, 0) - mean);
    loss += d * d;
    deviation += d;
  }
  n.value(0, 0) = static_cast<T>(loss / static_cast<double>(E));
  n.p[0] = static_cast<double>(mean);
  n.p[1] = deviation / static_cast<double>(E);
  t.store_ints(n, 0, s.edge_a);
  t.store_ints(n, 1, s.edge_b);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& X = t.value(n.in[0]);
    Matrix<T>& gV = t.grad(n.in[0]);
    const auto a = t.ints(n, 0), b = t.ints(n, 1);
    const Index E = n.saved.rows();
    const T mean = static_cast<T>(n.p[0]), mean_deviation = static_cast<T>(n.p[1]);
    const T scale = 2 * n.grad(0, 0) / static_cast<T>(E);
    for (Index e = 0; e < E; ++e) {
      const T l = n.saved(e, 0);
      if (!(l > 0)) continue;
      const std::size_t k = static_cast<std::size_t>(e);
      const Vec3<T> g = (scale * (l - mean - mean_deviation) / l) * (row3(X, a[k]) - row3(X, b[k]));
      row3(gV, a[k]) += g;
      row3(gV, b[k]) -= g;
    }
  });
}

// d_i = V_i - 1/|N_i| sum_{j in N_i} V_j (d_i = V_i for an isolated vertex), L = mean |d_i|^2:
// gV_i += 2 g d_i / #V, gV_j -= 2 g d_i / (#V |N_i|). The node keeps the one-ring neighbours
// (int slot 0), their offsets per vertex (slot 1) and d (saved).
template <class T>
Tensor<T> laplacian_loss(const Tensor<T>& V, const MeshStructure& s) {
  check_vertices("laplacian_loss", V, s);
  Tape<T>& t = V.tape();
  const Index nv = s.num_vertices;
  Node<T>& n = t.push("laplacian_loss", {V}, 1, 1);
  std::vector<int>& offsets = t.scratch_ints(0);
  offsets.assign(static_cast<std::size_t>(nv) + 1, 0);
  for (std::size_t k = 0; k < s.ring_vertex.size(); ++k) {
    PELVIMESH_ASSERT(k == 0 || s.ring_vertex[k - 1] <= s.ring_vertex[k]);  // grouped by vertex
    ++offsets[static_cast<std::size_t>(s.ring_vertex[k]) + 1];
  }
  for (Index i = 0; i < nv; ++i) offsets[static_cast<std::size_t>(i) + 1] += offsets[static_cast<std::size_t>(i)];
  const Matrix<T>& X = t.value(V);
  n.saved.resize(nv, 3);
  double total = 0;
  for (Index i = 0; i < nv; ++i) {
    const int k0 = offsets[static_cast<std::size_t>(i)], k1 = offsets[static_cast<std::size_t>(i) + 1];
    Vec3<T> ring = Vec3<T>::Zero();
    for (int k = k0; k < k1; ++k) ring += row3(X, s.ring_neighbor[static_cast<std::size_t>(k)]);
    if (k1 > k0) ring /= static_cast<T>(k1 - k0);
    row3(n.saved, i) = row3(X, i) - ring;
    total += static_cast<double>(row3(n.saved, i).squaredNorm());
  }
  n.value(0, 0) = static_cast<T>(total / static_cast<double>(nv));
  t.store_ints(n, 0, s.ring_neighbor);
  t.store_ints(n, 1, offsets);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    Matrix<T>& gV = t.grad(n.in[0]);
    const auto neighbor = t.ints(n, 0), offsets = t.ints(n, 1);
    const Index nv = n.saved.rows();
    const T scale = 2 * n.grad(0, 0) / static_cast<T>(nv);
    for (Index i = 0; i < nv; ++i) {
      const Vec3<T> g = scale * row3(n.saved, i);
      row3(gV, i) += g;
      const int k0 = offsets[static_cast<std::size_t>(i)], k1 = offsets[static_cast<std::size_t>(i) + 1];
      if (k1 == k0) continue;
      const Vec3<T> share = g / static_cast<T>(k1 - k0);
      for (int k = k0; k < k1; ++k) row3(gV, neighbor[static_cast<std::size_t>(k)]) -= share;
    }
  });
}

// L = 1 - 1/#F sum_f <n_f, t_f>  ->  dL/dn_f = -g t_f / #F, then through FaceNormal.
template <class T>
Tensor<T> normal_loss(const Tensor<T>& V, const MeshStructure& s, const Matrix<T>& target_normals) {
  if (target_normals.rows() != s.F.rows() || target_normals.cols() != 3)
    ad::throw_shape_error("normal_loss", "expected one target normal per face");
  check_vertices("normal_loss", V, s);
  Tape<T>& t = V.tape();
  Node<T>& n = t.push("normal_loss", {V}, 1, 1);
  const Matrix<T>& X = t.value(V);
  double total = 0;
  for (Index f = 0; f < s.F.rows(); ++f)
    total += static_cast<double>(FaceNormal<T>(X, s.F.row(f).data()).n.dot(row3(target_normals, f)));
  n.value(0, 0) = static_cast<T>(1.0 - total / static_cast<double>(s.F.rows()));
  n.saved = target_normals;
  t.store_ints(n, 0, corners(s));
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& X = t.value(n.in[0]);
    const int* c = t.ints(n, 0).data();
    Matrix<T>& gV = t.grad(n.in[0]);
    const T scale = -n.grad(0, 0) / static_cast<T>(n.saved.rows());
    for (Index f = 0; f < n.saved.rows(); ++f)
      FaceNormal<T>(X, c + 3 * f).backward(scale * row3(n.saved, f), c + 3 * f, gV);
  });
}

// L = 1 - 1/#P sum_(f,g) <n_f, n_g> over the face pairs of interior edges (0 when there are
// none): dL/dn_f = -g/#P sum of the partner normals of f, then through FaceNormal. The node keeps
// F (int slot 0), the pairs flattened (slot 1) and the unit normals (saved).
template <class T>
Tensor<T> normal_consistency_loss(const Tensor<T>& V, const MeshStructure& s) {
  check_vertices("normal_consistency_loss", V, s);
  Tape<T>& t = V.tape();
  Node<T>& n = t.push("normal_consistency_loss", {V}, 1, 1);
  const Matrix<T>& X = t.value(V);
  n.saved.resize(s.F.rows(), 3);
  for (Index f = 0; f < s.F.rows(); ++f) row3(n.saved, f) = FaceNormal<T>(X, s.F.row(f).data()).n;
  const std::size_t pairs = s.face_pair_a.size();
  std::vector<int>& flat = t.scratch_ints(0);
  flat.resize(2 * pairs);
  double total = 0;
  for (std::size_t k = 0; k < pairs; ++k) {
    flat[2 * k] = s.face_pair_a[k];
    flat[2 * k + 1] = s.face_pair_b[k];
    total += static_cast<double>(row3(n.saved, s.face_pair_a[k]).dot(row3(n.saved, s.face_pair_b[k])));
  }
  n.value(0, 0) = pairs == 0 ? T(0) : static_cast<T>(1.0 - total / static_cast<double>(pairs));
  t.store_ints(n, 0, corners(s));
  t.store_ints(n, 1, flat);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const auto pair = t.ints(n, 1);
    const std::size_t pairs = pair.size() / 2;
    if (pairs == 0) return;
    const T scale = -n.grad(0, 0) / static_cast<T>(pairs);
    Matrix<T>& G = t.scratch();  // dL/dn per face
    G.setZero(n.saved.rows(), 3);
    for (std::size_t k = 0; k < pairs; ++k) {
      row3(G, pair[2 * k]) += scale * row3(n.saved, pair[2 * k + 1]);
      row3(G, pair[2 * k + 1]) += scale * row3(n.saved, pair[2 * k]);
    }
    const Matrix<T>& X = t.value(n.in[0]);
    const int* c = t.ints(n, 0).data();
    Matrix<T>& gV = t.grad(n.in[0]);
    for (Index f = 0; f < n.saved.rows(); ++f) FaceNormal<T>(X, c + 3 * f).backward(row3(G, f), c + 3 * f, gV);
  });
}

#define PM_INSTANTIATE(T)                                                                                 \
  template Tensor<T> surface_points(const Tensor<T>&, const MeshStructure&, ad::IndexSpan, const Matrix<T>&); \
  template Tensor<T> face_normals(const Tensor<T>&, const MeshStructure&);                                \
  template Tensor<T> chamfer_loss(const Tensor<T>&, const Tensor<T>&, ad::IndexSpan, ad::IndexSpan);      \
  template Tensor<T> edge_loss(const Tensor<T>&, const MeshStructure&);                                   \
  template Tensor<T> laplacian_loss(const Tensor<T>&, const MeshStructure&);                              \
  template Tensor<T> normal_loss(const Tensor<T>&, const MeshStructure&, const Matrix<T>&);               \
  template Tensor<T> normal_consistency_loss(const Tensor<T>&, const MeshStructure&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::optim
