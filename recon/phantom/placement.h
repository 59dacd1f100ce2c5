// Where the slices of a sagittal MRI fall on the anatomy: a slice phase and a tilt (issue 18:
// every fidelity figure is the mean and the worst over such placements).
//
// A tilted grid is the anatomy tilted the other way under an axis-aligned grid, so a placement
// rotates the meshes (about the centre of their common bounding box) and keeps the grid's axes
// on the world axes, as a judge that needs axis-aligned voxels (peer_fidelity.py) requires; the
// rotated meshes are the truth of that placement.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/image.h"
#include "geometry/mesh.h"
#include "recon/phantom/mri_grid.h"
#include "recon/phantom/rasterize.h"

namespace pm::phantom {

struct Placement {
  double slice_phase = 0.0;  // in [0, 1): shift of the slices, in slice spacings
  double tilt_deg = 0.0;     // rotation of the anatomy ...
  Eigen::Vector3d tilt_axis = Eigen::Vector3d::UnitZ();  // ... about this unit axis
};

// Placement k of `count` (0 <= k < count): slice phase k / count; no tilt for k = 0 (the grid of
// `rasterize --sagittal-mri`), else an angle uniform in [0, max_tilt_deg] about a uniformly
// random axis, from Rng(seed).split(k). Throws InputError on k outside [0, count) or a tilt
// outside [0, 45] degrees.
Placement placement(int k, int count, double max_tilt_deg = 10.0, std::uint64_t seed = 0);

struct PlacedAnatomy {
  std::vector<geo::Mesh> truth;  // the meshes rotated by the tilt (world mm)
  geo::LabelMap labels;          // rasterised on the sagittal grid around them, shifted by the phase
};

// The meshes under placement p: rotated, then rasterised with labels[m] on sagittal_mri_grid
// (`mri` with its slice_phase replaced by p's, no obliquity of its own).
PlacedAnatomy place(const std::vector<const geo::Mesh*>& meshes, const std::vector<int>& labels, const Placement& p,
                    const SagittalMriOptions& mri = {}, const RasterizeOptions& options = {});

}  // namespace pm::phantom
