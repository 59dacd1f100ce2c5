#include "tests/recon/evaluate/eval_fixture.h"

#include <unistd.h>

#include <fstream>

#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "recon/hot_start.h"
#include "recon/phantom/mri_grid.h"
#include "recon/phantom/rasterize.h"
#include "tests/support/untrained_model.h"

namespace pm::test {

namespace fs = std::filesystem;

namespace {

geo::Mesh ellipsoid(double a, double b, double c, Eigen::RowVector3d centre) {
  geo::Mesh e = geo::icosphere(4);
  e.V.col(0) *= a;
  e.V.col(1) *= b;
  e.V.col(2) *= c;
  e.V.rowwise() += centre;
  return e;
}

}  // namespace

EvalFixture::EvalFixture(const std::string& name)
    : dir(fs::temp_directory_path() / ("pelvimesh_" + name + "_" + std::to_string(::getpid()))) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const geo::Mesh a = ellipsoid(28, 20, 16, {0, 0, 0});
  const geo::Mesh b = ellipsoid(18, 14, 22, {0, -45, 5});
  Rng rng(0);
  const phantom::ImageGrid grid = phantom::sagittal_mri_grid({&a, &b}, {}, rng);
  geo::write_label_map((dir / "labels.nii.gz").string(), phantom::rasterize({&a, &b}, {1, 2}, grid));
  geo::write_mesh((dir / "a.stl").string(), a);
  manifest = (dir / "cases.csv").string();
  std::ofstream(manifest) << "mask,label,organ,truth_surface\n"
                             "labels.nii.gz,1,bladder,a.stl\n"
                             "labels.nii.gz,2,uterus,\n"
                             "labels.nii.gz,9,rectum,\n";
  model = (dir / "tiny.pmw").string();
  write_untrained_model(model, {.template_level = 3, .points = 400, .seed = 7, .name = "tiny-untrained"});
}

EvalFixture::~EvalFixture() { fs::remove_all(dir); }

eval::MethodOptions quick_method_options() {
  eval::MethodOptions o;
  o.fit.iterations = 40;
  o.fit.template_level = 3;
  o.fit.coarse_levels = 1;
  o.fit.target_points = 1000;
  o.curve_every = 10;
  o.measure.cd_samples = 800;
  o.measure.distance_samples = 800;
  o.measure.curve_samples = 300;
  o.measure.dsc_grid = 32;
  return o;
}

}  // namespace pm::test
