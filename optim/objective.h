// The shared objective of the paper (eq. 3-7, ../shared/METHOD.md §4) for one mesh against one
// target point cloud, split into its structure step (sampling, nearest neighbours: off the tape)
// and its value step (the differentiable terms). Cold-start fitting, stage-2 training and
// inference refinement all evaluate it through this one function.
#pragma once

#include <vector>

#include "autodiff/autodiff.h"
#include "common/rng.h"
#include "geometry/point_grid.h"
#include "geometry/sampling.h"
#include <memory>

#include "geometry/canonical.h"
#include "optim/losses/exclusion_loss.h"
#include "optim/losses/mesh_losses.h"

namespace pm::optim {

struct ObjectiveWeights {
  double chamfer = 1.0;
  double edge = 1.0;      // alpha
  double laplacian = 0.1;  // beta
  double normal = 0.01;   // gamma
  double normal_consistency = 0.0;  // optional regulariser, off in the paper's objective
  double edge_length = 0.0;         // PyTorch3D's mean squared edge length (target 0), off
  double laplacian_norm = 0.0;      // PyTorch3D's unsquared uniform Laplacian, off
  // Non-interpenetration of one patient's organs (losses/exclusion_loss.h); active only when the
  // target has exclusion fields (several organs reconstructed together).
  double exclusion = 100.0;
};

// A target: points (with unit normals) sampled on the organ's initial surface, in the frame the
// mesh is optimised in (canonical units), and the grid that finds their nearest neighbours.
struct Target {
  ad::Matrix<float> points;   // #Q x 3
  ad::Matrix<float> normals;  // #Q x 3
  geo::PointGrid<float> grid;
  geo::CanonicalFrame frame;  // canonical -> world mm of the frame the target is in
  // The other organs of the patient to stay out of (null: none), in world mm through `frame`.
  std::shared_ptr<const ExclusionFields> exclusion;

  Target(ad::Matrix<float> points, ad::Matrix<float> normals);
};

struct ObjectiveOptions {
  ObjectiveWeights weights;
  int mesh_samples = 5000;  // points resampled on the mesh each evaluation; 0: use the vertices
  // Target points matched to the mesh in the chamfer's second direction, drawn anew (uniformly,
  // with replacement) at each evaluation when the target holds more; 0: all of them. The first
  // direction always sees every target point: a dense target costs no more queries, and the
  // second mean is estimated without bias.
  int target_samples = 5000;
};

// The buffers of one evaluation, reused by the next one so that a fit's inner loop allocates
// nothing: the sampler's table, the samples' faces and weights, the queries and matches, the grid
// over the mesh samples, the terms' gradients before they go on the tape. Holds nothing that
// changes a result. One per thread of evaluations.
struct ObjectiveWorkspace {
  geo::AreaSampler sampler;
  Eigen::VectorXi sample_face;
  ad::Matrix<float> sample_bary;
  geo::PointGrid<float>::Points queries;  // the mesh samples, then the face centroids
  std::vector<int> to_target, to_mesh;
  ad::Matrix<float> target_subset;          // the target points of the second direction, when drawn
  std::vector<float> squared, squared_mesh;  // distances of the matches (unused)
  geo::PointGrid<float> mesh_grid;
  ad::Matrix<float> target_normals;
  ad::Matrix<float> edge_gradient, laplacian_gradient, normal_gradient, consistency_gradient;  // dL/dV of each term
  ad::Matrix<float> edge_length_gradient, laplacian_norm_gradient, exclusion_gradient;
};

struct ObjectiveTerms {
  ad::Tensor<float> total, chamfer, edge, laplacian, normal, normal_consistency, edge_length, laplacian_norm, exclusion;
};

// Evaluates the objective for vertex positions V (#V x 3 on the tape) of a mesh with
// connectivity `structure`; `rng` draws the mesh samples. The values of every term are on the
// tape (terms with weight 0 are not computed and stay invalid). The result does not depend on
// the workspace (a fresh one gives the same bits) nor on the thread count.
ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& structure, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng, ObjectiveWorkspace& workspace);
// The same with a temporary workspace.
ObjectiveTerms evaluate_objective(const ad::Tensor<float>& V, const MeshStructure& structure, const Target& target,
                                  const ObjectiveOptions& options, Rng& rng);

}  // namespace pm::optim
