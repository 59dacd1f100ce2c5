#include "tests/support/synthetic_set.h"

#include <filesystem>
#include <sstream>

#include "common/file_io.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "tests/support/sagittal.h"

namespace pm::test {

SyntheticSet synthetic_set(const std::string& name, int train, int val, unsigned seed) {
  namespace fs = std::filesystem;
  SyntheticSet set;
  set.dir = (fs::temp_directory_path() / ("pelvimesh_train_" + name)).string();
  fs::remove_all(set.dir);
  fs::create_directories(set.dir);
  std::ostringstream csv;
  csv << "mask,label,organ,truth_surface,split\n";
  Rng rng(seed);
  for (int i = 0; i < train + val; ++i) {
    const bool round = i % 2 == 0;
    geo::Mesh organ = geo::icosphere(4);
    const Eigen::RowVector3d axes = round ? Eigen::RowVector3d(rng.uniform(18, 24), rng.uniform(15, 20), rng.uniform(12, 16))
                                          : Eigen::RowVector3d(rng.uniform(30, 40), rng.uniform(10, 13), rng.uniform(9, 12));
    organ.V = organ.V.array().rowwise() * axes.array();
    organ.V.rowwise() += Eigen::RowVector3d(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const geo::Mask mask = sagittal_mask(organ, 5.0, 1.5, 6.0, 1);
    geo::LabelMap labels(mask.dims, mask.voxel_to_world, 0);
    const int label = round ? 1 : 2;
    for (std::size_t v = 0; v < mask.size(); ++v) labels.data[v] = mask.data[v] ? label : 0;
    const std::string id = "case" + std::to_string(i);
    geo::write_label_map((fs::path(set.dir) / (id + ".nii.gz")).string(), labels);
    geo::write_mesh((fs::path(set.dir) / (id + ".stl")).string(), organ);
    csv << id << ".nii.gz," << label << ',' << (round ? "round" : "long") << ',' << id << ".stl,"
        << (i < train ? "train" : "val") << '\n';
  }
  set.csv = (fs::path(set.dir) / "cases.csv").string();
  write_file_atomic(set.csv, csv.str());
  return set;
}

}  // namespace pm::test
