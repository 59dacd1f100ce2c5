// Issue acceptance on real data: the three atlas meshes voxelised as sagittal MRI masks, the
// classic surface pipeline, and the distance of each surface to the true mesh.
#include <doctest/doctest.h>

#include <cstdio>

#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/metrics.h"
#include "geometry/smoothing.h"
#include "recon/initial_surface.h"
#include "recon/organ_summary.h"
#include "tests/support/run.h"
#include "tests/support/sagittal.h"
#include "tests/support/shared_data.h"

using namespace pm;

TEST_CASE("real meshes as sagittal MRI masks: surfaces overlay the truth and re-voxelise to the mask" * pm::test::needs_shared_data()) {
  for (const std::string name : {"hra_male_bladder", "hra_female_uterus", "hra_male_rectum"}) {
    CAPTURE(name);
    const geo::Mesh truth = geo::read_mesh(test::shared_data(std::string("real/meshes/") + name + ".stl"));
    const geo::Mask mask = test::sagittal_mask(truth);
    double mc_distance = 0;
    for (auto method : {recon::SurfaceMethod::marching_cubes, recon::SurfaceMethod::slice_interpolation})
      for (auto smoother : {geo::Smoother::none, geo::Smoother::taubin}) {
        recon::InitialSurfaceOptions options;
        options.method = method;
        const recon::InitialSurface initial = recon::initial_surface(mask, name, options);
        const geo::Mesh mesh = geo::smooth(initial.mesh, smoother);
        const recon::SurfaceFacts facts = recon::surface_facts(mesh, initial.mask);
        Rng rng(1);
        const geo::SurfaceDistances d = geo::surface_distances(mesh, truth, 20000, rng);
        const std::string variant = std::string(method == recon::SurfaceMethod::marching_cubes ? "mc" : "interpolated") +
                                    (smoother == geo::Smoother::none ? "" : "+taubin");
        MESSAGE(name << " " << variant << ": mean " << d.mean_symmetric
                     << " mm, hd95 " << d.hd95 << " mm, native DSC " << facts.native_dsc);
        INFO(facts.report.summary());
        CHECK(facts.report.fe_ready());
        if (smoother != geo::Smoother::none) continue;
        CHECK(d.mean_symmetric < 1.0);
        if (method == recon::SurfaceMethod::marching_cubes) {
          CHECK(facts.native_dsc >= 0.99);
          mc_distance = d.mean_symmetric;
        } else {
          CHECK(d.mean_symmetric < mc_distance);  // interpolation removes terraces
        }
      }
  }
}

TEST_CASE("AMOS and MSD masks: closed genus-0 outward surfaces whose volumes match the labels" * pm::test::needs_shared_data()) {
  struct Case {
    std::string file;
    int label;
  };
  for (const Case& c : {Case{"real/masks/amos_0013_ct_labels.nii.gz", 14}, Case{"real/masks/amos_0013_ct_labels.nii.gz", 15},
                        Case{"real/masks/msd_prostate_mri_whole.nii.gz", 1}}) {
    CAPTURE(c.file);
    CAPTURE(c.label);
    const geo::LabelMap labels = geo::read_label_map(test::shared_data(c.file));
    const recon::InitialSurface initial = recon::initial_surface(labels, {c.label}, c.file);
    const recon::SurfaceFacts facts = recon::surface_facts(initial.mesh, initial.mask);
    INFO(facts.report.summary());
    CHECK(facts.report.fe_ready());
    CHECK(facts.report.genus == 0);
    CHECK(facts.report.outward);
    // Marching cubes cuts the corners of the voxel staircase: a little less than the voxel volume.
    CHECK(facts.volume_ml == doctest::Approx(facts.mask_volume_ml).epsilon(0.03));
    CHECK(facts.volume_ml <= facts.mask_volume_ml);
    CHECK(facts.native_dsc > 0.99);
  }
}
