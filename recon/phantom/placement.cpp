#include "recon/phantom/placement.h"

#include <limits>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/rng.h"

namespace pm::phantom {

Placement placement(int k, int count, double max_tilt_deg, std::uint64_t seed) {
  if (count < 1 || k < 0 || k >= count)
    throw InputError("placement: index " + std::to_string(k) + " outside [0, " + std::to_string(count) + ")");
  if (!(max_tilt_deg >= 0.0 && max_tilt_deg <= 45.0)) throw InputError("placement: tilt must be in [0, 45] degrees");
  Placement p;
  p.slice_phase = static_cast<double>(k) / count;
  if (k == 0 || max_tilt_deg == 0.0) return p;
  Rng rng = Rng(seed).split(static_cast<std::uint64_t>(k));
  Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
  p.tilt_axis = axis.norm() > 1e-9 ? axis.normalized() : Eigen::Vector3d::UnitZ();
  p.tilt_deg = rng.uniform(0.0, max_tilt_deg);
  return p;
}

PlacedAnatomy place(const std::vector<const geo::Mesh*>& meshes, const std::vector<int>& labels, const Placement& p,
                    const SagittalMriOptions& mri, const RasterizeOptions& options) {
  Eigen::RowVector3d lo = Eigen::RowVector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const geo::Mesh* m : meshes) {
    if (m->V.rows() == 0) throw InputError("place: empty mesh");
    lo = lo.cwiseMin(m->V.colwise().minCoeff());
    hi = hi.cwiseMax(m->V.colwise().maxCoeff());
  }
  const Eigen::RowVector3d centre = 0.5 * (lo + hi);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(p.tilt_deg * std::numbers::pi / 180.0, p.tilt_axis).toRotationMatrix();
  PlacedAnatomy out;
  for (const geo::Mesh* m : meshes)
    out.truth.push_back(geo::Mesh{((m->V.rowwise() - centre) * R.transpose()).rowwise() + centre, m->F});
  std::vector<const geo::Mesh*> rotated;
  for (const geo::Mesh& m : out.truth) rotated.push_back(&m);
  SagittalMriOptions o = mri;
  o.max_obliquity_deg = 0.0;
  o.slice_phase = p.slice_phase;
  Rng unused(0);
  out.labels = rasterize(rotated, labels, sagittal_mri_grid(rotated, o, unused), options);
  return out;
}

}  // namespace pm::phantom
