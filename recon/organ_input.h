// Label map + organ label -> the network's input (METHOD.md §1-3): the cleaned mask and its
// initial surface (recon/initial_surface.h), the organ's canonical frame, and N points sampled
// area-uniformly on the initial surface in that frame with their unit normals.
//
// The one function that training (dataset, augmentation, validation) and inference
// (`reconstruct`) call, so both see the same input for the same mask (tested). The organ's
// identity is not part of it: the caller maps an organ name to a slot of the model
// (recon/hot_start.h, organ_slot).
//
//   initial  the cleaned mask (cropped, same world grid) and the closed initial surface, world mm
//   frame    geo::CanonicalFrame::of(initial.mesh.V): the frame make_fit_target (recon/fit.h)
//            builds, so a prediction in it is a valid start for fit_template (tested)
//   points   #N x 3 area-uniform samples of initial.mesh in the canonical frame (Rng(seed))
//   normals  #N x 3 unit normals of the faces under the samples (outward)
// Throws what initial_surface throws (InputError / FileError naming `source`: label absent,
// empty or tiny mask, several components under strict) and InputError for points < 1.
#pragma once

#include <cstdint>
#include <string>

#include "geometry/canonical.h"
#include "geometry/image.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"

namespace pm::recon {

inline InitialSurfaceOptions default_organ_surface() {
  InitialSurfaceOptions o;
  o.method = default_fit_target;  // the surface the fit (and stage 2) fits
  return o;
}

struct OrganInputOptions {
  InitialSurfaceOptions surface = default_organ_surface();
  int points = 2048;
  std::uint64_t seed = 0;
};

struct OrganInput {
  InitialSurface initial;
  geo::CanonicalFrame frame;
  geo::MatX3d points, normals;
};

OrganInput make_organ_input(const geo::LabelMap& labels, int label, const std::string& source,
                            const OrganInputOptions& options = {});
// The same from a binary mask (e.g. one organ's file, or an augmented re-rasterisation).
OrganInput make_organ_input(const geo::Mask& mask, const std::string& source, const OrganInputOptions& options = {});
// The same from an initial surface already made (the network's part of the input only).
OrganInput make_organ_input(InitialSurface initial, const OrganInputOptions& options = {});

}  // namespace pm::recon
