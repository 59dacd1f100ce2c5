// The differentiable mesh losses of the objective (paper eq. 4-8, ../shared/METHOD.md §4), one
// implementation each, on autodiff tensors; the same functions serve the cold-start fit, network
// training (stage 2) and inference refinement. All terms are means, in the units of V.
//
//   V          #V x 3 vertex positions on the tape
//   structure  connectivity (MeshStructure), off the tape
// Each function records ONE tape node (a fused kernel: forward value and a captureless backward,
// serial loops, so the bits do not depend on the thread count); sums are accumulated in double.
// The scalar terms of V alone (edge, edge length, Laplacian, Laplacian norm, normal, normal consistency) compute dL/dV with
// their value, in one pass, and their backward only scales it.
// Empty inputs: a mesh always has faces and edges (MeshStructure refuses empty F); a point set
// may not be empty (chamfer_loss throws ShapeError). ShapeError also for V not
// structure.num_vertices x 3, and for face or match indices out of range.
#pragma once

#include "autodiff/autodiff.h"
#include "optim/losses/mesh_structure.h"

namespace pm::optim {

// Points on the mesh surface: P_s = w_s0 V[F(f_s,0)] + w_s1 V[F(f_s,1)] + w_s2 V[F(f_s,2)],
// differentiable in V through the fixed barycentric weights (#S x 3, off the tape).
template <class T>
ad::Tensor<T> surface_points(const ad::Tensor<T>& V, const MeshStructure& structure, ad::IndexSpan face,
                             const ad::Matrix<T>& bary);

// Unit face normals by the right-hand rule over F's corners: #F x 3. A zero-area face gets its
// cross product / 1e-12 (~0), as ad::normalize_rows.
template <class T>
ad::Tensor<T> face_normals(const ad::Tensor<T>& V, const MeshStructure& structure);

// Symmetric squared chamfer (eq. 8): mean_p |p - Q[p_to_q[p]]|^2 + mean_q |q - P[q_to_p[q]]|^2.
// The matches are nearest neighbours found off the tape (geo::PointGrid or the KD-tree); only
// the distances are differentiated. Either point set may be a constant.
template <class T>
ad::Tensor<T> chamfer_loss(const ad::Tensor<T>& P, const ad::Tensor<T>& Q, ad::IndexSpan p_to_q,
                           ad::IndexSpan q_to_p);
// The same with another point set in the second direction (e.g. a random subset of Q):
// mean_p |p - Q[p_to_q[p]]|^2 + mean_r |r - P[r_to_p[r]]|^2 over the rows r of R.
template <class T>
ad::Tensor<T> chamfer_loss(const ad::Tensor<T>& P, const ad::Tensor<T>& Q, const ad::Tensor<T>& R,
                           ad::IndexSpan p_to_q, ad::IndexSpan r_to_p);

// Edge-length regulariser (eq. 4): mean over edges of (|e| - mean |e|)^2.
template <class T>
ad::Tensor<T> edge_loss(const ad::Tensor<T>& V, const MeshStructure& structure);

// Uniform Laplacian smoothness (eq. 5): mean over vertices of |v_i - mean of its one-ring|^2
// (a vertex without neighbours contributes |v_i|^2, as ad::segment_mean's empty segment).
template <class T>
ad::Tensor<T> laplacian_loss(const ad::Tensor<T>& V, const MeshStructure& structure);

// Squared edge length (PyTorch3D's mesh_edge_loss with target length 0): mean over edges of
// |e|^2. A membrane energy: it pulls every vertex towards its neighbours (shrinks).
template <class T>
ad::Tensor<T> edge_length_loss(const ad::Tensor<T>& V, const MeshStructure& structure);

// Unsquared uniform Laplacian (PyTorch3D's mesh_laplacian_smoothing, "uniform"): mean over
// vertices of |v_i - mean of its one-ring| (the gradient of a zero vector is taken as 0).
template <class T>
ad::Tensor<T> laplacian_norm_loss(const ad::Tensor<T>& V, const MeshStructure& structure);

// Normal alignment (eq. 6): mean over faces of 1 - <n_f, n_gt_f>, n_gt_f (#F x 3, unit, off the
// tape) the normal of the target point nearest to the face centroid.
template <class T>
ad::Tensor<T> normal_loss(const ad::Tensor<T>& V, const MeshStructure& structure, const ad::Matrix<T>& target_normals);

// Normal consistency (optional regulariser, as PyTorch3D's): mean over interior edges of
// 1 - <n_f, n_g> for the two faces f, g of the edge; 0 for a mesh without interior edges.
template <class T>
ad::Tensor<T> normal_consistency_loss(const ad::Tensor<T>& V, const MeshStructure& structure);

// The scalar terms off the tape: the value, and dL/dV into *gradient (#V x 3, overwritten) unless
// it is null. They are the kernels of the tape ops above (one implementation each), pure
// functions of their arguments, so several may run at once on different threads (the objective
// runs them next to its neighbour searches). record_term puts such a result on V's tape as one
// node whose backward adds g * gradient (the gradient's storage is swapped into the node).
template <class T>
T edge_term(const ad::Matrix<T>& V, const MeshStructure& structure, ad::Matrix<T>* gradient);
template <class T>
T laplacian_term(const ad::Matrix<T>& V, const MeshStructure& structure, ad::Matrix<T>* gradient);
template <class T>
T edge_length_term(const ad::Matrix<T>& V, const MeshStructure& structure, ad::Matrix<T>* gradient);
template <class T>
T laplacian_norm_term(const ad::Matrix<T>& V, const MeshStructure& structure, ad::Matrix<T>* gradient);
template <class T>
T normal_term(const ad::Matrix<T>& V, const MeshStructure& structure, const ad::Matrix<T>& target_normals,
              ad::Matrix<T>* gradient);
template <class T>
T normal_consistency_term(const ad::Matrix<T>& V, const MeshStructure& structure, ad::Matrix<T>* gradient);
template <class T>
ad::Tensor<T> record_term(const char* op, const ad::Tensor<T>& V, T value, ad::Matrix<T>& gradient);

}  // namespace pm::optim
