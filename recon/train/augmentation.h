// Augmentation (METHOD.md §8): new staircases of one organ, made the way an MRI makes them.
//
// A variant moves the organ's source surface (the phantom's true surface; the pseudo-label's
// surface for a case without one) by a small random affine map about its centroid,
//   x' = c + R S (x - c),  R a rotation by <= max_rotation_deg about a random axis,
//                          S = diag(1 + s_x, 1 + s_y, 1 + s_z), |s| <= max_scaling (world axes),
// and re-rasterises it (recon/phantom rasterize, partial volume) on a sagittal MRI grid placed
// around it with a random tilt (<= max_tilt_deg, phantom::SagittalMriOptions::max_obliquity_deg)
// and a random phase of the slices and pixels (the grid shifted by U[0, 1) voxel along each
// axis). The network then sees that mask through make_organ_input, exactly as at inference; its
// pseudo-label moves with the same map (augmented_vertices). Everything is drawn from the given
// stream, so a variant is a function of (seed, case, variant).
#pragma once

#include <Eigen/Core>

#include "common/rng.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "recon/phantom/mri_grid.h"

namespace pm::recon::train {

struct AugmentOptions {
  int variants = 3;              // augmented copies per training organ; 0: none
  double max_rotation_deg = 10;  // METHOD.md §8
  double max_scaling = 0.10;     // METHOD.md §8
  double max_tilt_deg = 10;      // of the slices
  phantom::SagittalMriOptions mri;  // 5 mm slices, 240 mm / 344 px (its obliquity is max_tilt_deg)
  int supersample = 3;           // partial-volume samples per voxel axis (odd)
};

struct Augmentation {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();  // R S
  double rotation_deg = 0;
  Eigen::Vector3d scaling = Eigen::Vector3d::Ones();
};

// The map of a variant for a surface with this centroid (rotation and scaling drawn from rng).
Augmentation draw_augmentation(const Eigen::Vector3d& centre, const AugmentOptions& options, Rng& rng);

// V (#V x 3, world mm) moved by the map.
geo::MatX3d augmented_vertices(const Augmentation& a, const geo::MatX3d& V);

// The moved surface rasterised as label 1 on a tilted, phase-shifted sagittal grid (rng draws
// the tilt and phase). Throws InputError when the surface does not fit the field of view.
geo::LabelMap augmented_label_map(const geo::Mesh& moved, const AugmentOptions& options, Rng& rng);

}  // namespace pm::recon::train
