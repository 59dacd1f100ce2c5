#include "recon/organ_summary.h"

#include "geometry/labels.h"
#include "geometry/mesh_measures.h"
#include "geometry/metrics.h"

namespace pm::recon {

SurfaceFacts surface_facts(const geo::Mesh& mesh, const geo::Mask& mask) {
  SurfaceFacts f;
  f.vertices = static_cast<int>(mesh.V.rows());
  f.faces = static_cast<int>(mesh.F.rows());
  f.area_mm2 = geo::total_area(mesh);
  f.volume_ml = geo::signed_volume(mesh) / 1000.0;
  f.mask_volume_ml = static_cast<double>(geo::count_foreground(mask)) * mask.voxel_volume() / 1000.0;
  f.native_dsc = geo::dice_against_mask(mesh, mask);
  f.report = geo::check_mesh(mesh);
  return f;
}

Json to_json(const SurfaceFacts& f) {
  Json j = Json::object();
  j["vertices"] = f.vertices;
  j["faces"] = f.faces;
  j["area_mm2"] = f.area_mm2;
  j["volume_ml"] = f.volume_ml;
  j["mask_volume_ml"] = f.mask_volume_ml;
  j["native_dsc"] = f.native_dsc;
  j["fe_ready"] = f.report.fe_ready();
  j["genus"] = f.report.genus;
  j["components"] = f.report.components;
  j["outward"] = f.report.outward;
  j["self_intersections"] = static_cast<long>(f.report.self_intersections.size());
  j["degenerate_faces"] = f.report.degenerate_faces;
  j["check"] = f.report.summary();
  return j;
}

Json to_json(const FitResult::Retry& retry) {
  if (!retry.ran) return Json();
  Json j = Json::object();
  j["first_native_dsc"] = retry.first_native_dsc;
  j["iterations"] = retry.iterations;
  j["kept"] = retry.kept;
  return j;
}

}  // namespace pm::recon
