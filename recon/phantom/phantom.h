// One synthetic female pelvis: true organ surfaces and the sagittal MRI label map rasterised
// from them (issue 4, docs/phantom.md).
//
// generate_subject(seed, index):
//   1. anatomy parameters from the subject's own stream Rng(seed).split(index) (anatomy.h);
//   2. each organ's implicit meshed by marching cubes at mesh_spacing_mm (closed, manifold,
//      outward, genus 0 by construction and verified; vertices in float precision);
//   3. organs moved apart until disjoint: the uterus away from the bladder along the line of
//      their centroids in the sagittal plane, then the rectum posteriorly away from both, in
//      1 mm steps, until every vertex of one organ lies at least clearance_mm outside the
//      other's implicit (contact allowed, overlap never); then confirmed exactly: no triangle of
//      one organ touches a triangle of another (InternalError otherwise);
//   4. the label map on a sagittal MRI grid around the organs (mri_grid.h), rasterised with
//      partial volume from the true surfaces (rasterize.h): labels in organ order, so where
//      two organs claim a voxel the bladder wins over the uterus over the rectum;
//   5. optionally segmentation-like noise on a copy of the label map (segmentation_noise.h).
// A subject whose surface fails the topology check is redrawn from the next stream (attempt
// a uses Rng(seed).split(index).split(a)); after max_attempts it throws InternalError.
// Deterministic: the same (seed, index, options) gives the same bits, whatever the threads.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/json.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "recon/phantom/anatomy.h"
#include "recon/phantom/mri_grid.h"
#include "recon/phantom/segmentation_noise.h"

namespace pm::phantom {

struct PhantomOptions {
  double mesh_spacing_mm = 1.0;
  double clearance_mm = 0.5;
  SagittalMriOptions mri;
  int supersample = 5;                  // partial-volume samples per voxel axis; odd: no 50 % ties
  std::array<int, 3> labels{1, 2, 3};   // bladder, uterus, rectum
  NoiseLevel noise = NoiseLevel::none;
  int max_attempts = 8;
};

struct Subject {
  int index = 0;
  int attempt = 0;
  AnatomyParams params;
  std::array<geo::Mesh, 3> surfaces;          // index by int(Organ), world mm
  std::array<double, 3> volume_ml{};          // enclosed by the surfaces
  // Smallest implicit value of one organ at the other's vertices (~ mm of clearance), for the
  // pairs bladder-uterus, bladder-rectum, uterus-rectum.
  std::array<double, 3> clearance_mm{};
  Eigen::Vector3d uterus_shift_mm = Eigen::Vector3d::Zero(), rectum_shift_mm = Eigen::Vector3d::Zero();
  geo::LabelMap clean_labels;                 // rasterised true surfaces
  geo::LabelMap labels;                       // with segmentation noise (== clean when none)
};

Subject generate_subject(std::uint64_t seed, int index, const PhantomOptions& options = {});

// Closed, every edge in exactly two faces, consistently oriented, one component, Euler
// characteristic 2 (genus 0), positive signed volume. Used on every generated surface: the same
// facts geo::check_mesh reports, at a tenth of its cost (no self-intersection search; the
// tests run check_mesh on the generated surfaces).
bool is_closed_genus0_outward(const geo::Mesh& mesh);

// Parameters, realised volumes, clearances and shifts of a subject.
Json subject_json(const Subject& subject);

}  // namespace pm::phantom
