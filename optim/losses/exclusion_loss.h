// Non-interpenetration of the organs of one patient (beyond the paper): keeps every vertex of the
// organ being fitted on its own side of the mid-surface between its own signed distance field and
// each neighbouring organ's, so that organs which touch in the pelvis cannot grow into each other.
//
// For vertex v (canonical units of this organ's `frame`), x = frame.to_world(v) in mm, and each
// neighbour b:
//   g_b(x) = (phi_b(x) - phi_own(x)) / 2        mm; > 0 on this organ's side, 0 on the mid-surface
//   L = 1/#V sum_v sum_b relu(m - s g_b(x))^2    canonical units^2, s = frame.scale, m = s margin_mm
// phi are signed distances in mm, negative inside (e.g. the shape-based slice interpolation of each
// organ's mask, whose zero set is its initial surface). Where two interpolated organs overlap
// (possible between thick slices) the mid-surface splits the contested space between them; where
// they only touch it is their common boundary, so the term asks for a gap of 2 margin_mm there.
// Only the vertices are constrained; triangles that still cross are found and repaired after the
// fit (recon/organ_contacts.h). With no neighbours the term is 0.
#pragma once

#include <vector>

#include "autodiff/autodiff.h"
#include "geometry/canonical.h"
#include "geometry/field_sampler.h"

namespace pm::optim {

struct ExclusionFields {
  geo::ScalarField own;                     // this organ's signed distance (mm)
  std::vector<geo::ScalarField> neighbours;  // each neighbour's
  double margin_mm = 0.2;
};

// The value, and dL/dV into *gradient (#V x 3, overwritten) unless null; a pure function, so it
// may run beside the objective's other kernels. Serial loop, sums in double.
template <class T>
T exclusion_term(const ad::Matrix<T>& V, const ExclusionFields& fields, const geo::CanonicalFrame& frame,
                 ad::Matrix<T>* gradient);

// The same as one tape node (dL/dV computed with the value, backward scales it).
template <class T>
ad::Tensor<T> exclusion_loss(const ad::Tensor<T>& V, const ExclusionFields& fields, const geo::CanonicalFrame& frame);

}  // namespace pm::optim
