#include "recon/organ_input.h"

#include "common/error.h"
#include "common/rng.h"
#include "geometry/sampling.h"

namespace pm::recon {

OrganInput make_organ_input(InitialSurface initial, const OrganInputOptions& options) {
  if (options.points < 1) throw InputError("organ input: at least one point is needed, got " + std::to_string(options.points));
  OrganInput in;
  in.frame = geo::CanonicalFrame::of(initial.mesh.V);
  const geo::MatX3d canonical = in.frame.to_canonical(initial.mesh.V);
  Rng rng(options.seed);
  const geo::SurfaceSamples samples = geo::sample_surface(canonical, initial.mesh.F, options.points, rng);
  in.points = samples.points;
  in.normals = geo::sample_normals(canonical, initial.mesh.F, samples);
  in.initial = std::move(initial);
  return in;
}

OrganInput make_organ_input(const geo::Mask& mask, const std::string& source, const OrganInputOptions& options) {
  return make_organ_input(initial_surface(mask, source, options.surface), options);
}

OrganInput make_organ_input(const geo::LabelMap& labels, int label, const std::string& source,
                            const OrganInputOptions& options) {
  return make_organ_input(initial_surface(labels, {label}, source, options.surface), options);
}

}  // namespace pm::recon
