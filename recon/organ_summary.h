// Facts about one reconstructed surface, shared by the JSON summaries of surface, fit and demo.
#pragma once

#include "common/json.h"
#include "geometry/image.h"
#include "geometry/mesh.h"
#include "geometry/mesh_checks.h"
#include "recon/fit.h"

namespace pm::recon {

struct SurfaceFacts {
  int vertices = 0, faces = 0;
  double area_mm2 = 0, volume_ml = 0;
  double mask_volume_ml = 0;  // the (cleaned) mask it came from
  double native_dsc = 0;      // re-voxelised on the mask's grid against the mask
  geo::MeshReport report;
};

SurfaceFacts surface_facts(const geo::Mesh& mesh, const geo::Mask& mask);
Json to_json(const SurfaceFacts& facts);

// A fit's retry below FitOptions::min_native_dsc, for the JSON summaries of fit and reconstruct:
// null when the first run reached it, else {first_native_dsc, iterations, kept}.
Json to_json(const FitResult::Retry& retry);

}  // namespace pm::recon
