// Segmentation-like imperfections of a label map (real masks come from a segmentation, not from
// the anatomy). Applied per slice (voxel axis k is the slice axis), in this order:
//   1. boundary jitter: each voxel on an in-plane label boundary takes the label of the voxel at
//      a smooth random in-plane offset of at most one voxel per axis;
//   2. slice shifts: a fraction of the slices is shifted in-plane as a whole by up to
//      max_shift voxels per axis (zero-filled);
//   3. islands: small in-plane discs (radius 1-2 voxels) of an organ's label in the background
//      near that organ (within 8 voxels in-plane of its bounding box);
//   4. holes: small discs (radius 1 voxel) set to background deep inside an organ.
// NoiseLevel::none returns the input unchanged. Deterministic for a given rng state.
#pragma once

#include "common/rng.h"
#include "geometry/image.h"

namespace pm::phantom {

enum class NoiseLevel { none, mild, strong };

struct SegmentationNoise {
  double jitter = 0.0;          // amplitude of the offset field in voxels, in [0, 1]
  double shifted_slices = 0.0;  // fraction of slices shifted
  int max_shift = 0;            // voxels
  int islands = 0;
  int holes = 0;
};

// mild: jitter 0.7, 15% of slices shifted by <= 1 voxel, 2 islands, 1 hole;
// strong: jitter 1.0, 30% of slices shifted by <= 2 voxels, 6 islands, 3 holes.
SegmentationNoise noise_preset(NoiseLevel level);

geo::LabelMap add_segmentation_noise(const geo::LabelMap& labels, const SegmentationNoise& noise, Rng& rng);

}  // namespace pm::phantom
