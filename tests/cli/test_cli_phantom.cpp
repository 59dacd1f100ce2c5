// `pelvimesh phantom` and `pelvimesh rasterize` as a user runs them.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/file_io.h"
#include "common/json.h"
#include "geometry/io/nifti.h"
#include "recon/phantom/mri_grid.h"
#include "tests/support/phantom_files.h"
#include "tests/support/run.h"

namespace fs = std::filesystem;
using pm::test::run_cli;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_cli_phantom_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir;
}

long long count_label(const pm::geo::LabelMap& L, int label) {
  return std::count(L.data.begin(), L.data.end(), label);
}

}  // namespace

TEST_CASE("pelvimesh phantom: writes a cohort, refuses to overwrite without --force, rejects bad options") {
  const fs::path dir = temp_dir("cohort");
  const fs::path manifest = dir.parent_path() / "manifest.json";
  fs::remove(manifest);
  const auto r = run_cli("phantom --subjects 2 --seed 5 --noise mild -o " + dir.string() + " --json " + manifest.string());
  CHECK(r.exit_code == 0);
  CHECK(r.err.empty());  // not a terminal: no progress
  CHECK(pm::read_file(manifest.string()) == pm::read_file((dir / "cohort.json").string()));
  CHECK(pm::Json::read(manifest.string()).at("split_sizes").at("train").as_int() == 2);
  CHECK(fs::exists(dir / "P001/labels.nii.gz"));
  CHECK(fs::exists(dir / "P001/labels_clean.nii.gz"));
  CHECK(fs::exists(dir / "cohort.csv"));
  const auto again = run_cli("phantom --subjects 2 --seed 5 -o " + dir.string());
  CHECK(again.exit_code == 1);
  CHECK(again.err.find("exists") != std::string::npos);
  CHECK(std::count(again.err.begin(), again.err.end(), '\n') == 1);
  CHECK(run_cli("phantom --subjects 2 --seed 5 --force -o " + dir.string()).exit_code == 0);
  CHECK_FALSE(fs::exists(dir / "P001/labels_clean.nii.gz"));
  CHECK(run_cli("phantom --subjects 2 --seed 5 --noise mild --force -o " + dir.string()).exit_code == 0);
  CHECK(fs::exists(dir / "P001/labels_clean.nii.gz"));
  const auto bad = run_cli("phantom --noise loud -o " + dir.string());
  CHECK(bad.exit_code == 2);
  CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
  CHECK(run_cli("phantom --subjects 2").exit_code == 2);
  CHECK(run_cli("phantom --subjects 0 -o " + dir.string()).exit_code == 2);
  CHECK(run_cli("phantom --labels 1,2 -o " + dir.string()).exit_code == 2);
  CHECK(run_cli("phantom --labels 1,1,3 -o " + dir.string()).exit_code == 2);
  CHECK(run_cli("phantom --labels 1,x,3 -o " + dir.string()).exit_code == 2);
  const fs::path relabelled = dir / "relabelled";
  REQUIRE(run_cli("phantom --subjects 1 --labels 14,15,300 -o " + relabelled.string()).exit_code == 0);
  const pm::geo::LabelMap R = pm::geo::read_label_map((relabelled / "P000/labels.nii.gz").string());
  CHECK(count_label(R, 14) > 0);
  CHECK(count_label(R, 15) > 0);
  CHECK(count_label(R, 300) > 0);
  CHECK(count_label(R, 1) == 0);

  // rasterize --like: the true surfaces give back the noise-free label map exactly.
  const fs::path sub = dir / "P000";
  const fs::path mask = dir / "re.nii.gz";
  const auto ras = run_cli("rasterize " + (sub / "bladder.stl").string() + " " + (sub / "uterus.stl").string() + " " +
                           (sub / "rectum.stl").string() + " --like " + (sub / "labels.nii.gz").string() + " -o " +
                           mask.string());
  CHECK(ras.exit_code == 0);
  const pm::geo::LabelMap a = pm::geo::read_label_map(mask.string());
  const pm::geo::LabelMap b = pm::geo::read_label_map((sub / "labels_clean.nii.gz").string());
  CHECK(a.dims == b.dims);
  CHECK(a.voxel_to_world == b.voxel_to_world);
  CHECK(a.data == b.data);
  fs::remove_all(dir);
}

TEST_CASE("pelvimesh rasterize --sagittal-mri: a phantom bladder keeps its volume within partial-volume error") {
  const fs::path dir = temp_dir("rasterize");
  fs::create_directories(dir);
  const std::string stl = pm::test::phantom_files().bladder;
  const fs::path mask = dir / "bladder.nii.gz", json = dir / "volumes.json";
  const auto r = run_cli("rasterize " + stl + " --sagittal-mri --labels 14 --json " + json.string() + " -o " + mask.string());
  REQUIRE(r.exit_code == 0);
  const auto volumes = pm::Json::read(json.string());
  CHECK(volumes.at("orientation").as_string() == "PIL");
  REQUIRE(volumes.at("meshes").elements().size() == 1);
  const double mesh_ml = volumes.at("meshes").elements()[0].at("mesh_volume_ml").as_number();
  CHECK(mesh_ml > 50.0);
  const pm::geo::LabelMap L = pm::geo::read_label_map(mask.string());
  const pm::phantom::SagittalMriOptions mri;
  CHECK(L.dims[0] == mri.matrix_i);
  CHECK(L.dims[1] == mri.matrix_j);
  const double ml = count_label(L, 14) * L.voxel_volume() / 1000.0;
  CHECK(volumes.at("meshes").elements()[0].at("mask_volume_ml").as_number() == doctest::Approx(ml));
  CHECK(ml == doctest::Approx(mesh_ml).epsilon(0.01));
  // Oblique grid, same volume within the same error; the output exists now: refused, then forced.
  CHECK(run_cli("rasterize " + stl + " --sagittal-mri --obliquity 5 --seed 1 -o " + mask.string()).exit_code == 1);
  CHECK(run_cli("rasterize " + stl + " --sagittal-mri --obliquity 5 --seed 1 --force -o " + mask.string()).exit_code == 0);
  const pm::geo::LabelMap O = pm::geo::read_label_map(mask.string());
  CHECK(count_label(O, 1) * O.voxel_volume() / 1000.0 == doctest::Approx(mesh_ml).epsilon(0.01));
  CHECK(O.voxel_to_world != L.voxel_to_world);
  // Slice phase: the same grid shifted by half a slice (2.5 mm along -x for PIL).
  CHECK(run_cli("rasterize " + stl + " --sagittal-mri --slice-phase 0.5 --force -o " + mask.string()).exit_code == 0);
  const pm::geo::LabelMap H = pm::geo::read_label_map(mask.string());
  CHECK(H.voxel_to_world(0, 3) == doctest::Approx(L.voxel_to_world(0, 3) - 2.5).epsilon(1e-6));
  CHECK(count_label(H, 1) * H.voxel_volume() / 1000.0 == doctest::Approx(mesh_ml).epsilon(0.01));
  CHECK(run_cli("rasterize " + stl + " --sagittal-mri --slice-phase 1 --force -o " + mask.string()).exit_code == 2);
  // Usage errors: no grid, two grids, bad labels; a missing mesh is a failed run.
  CHECK(run_cli("rasterize " + stl + " -o " + mask.string()).exit_code == 2);
  CHECK(run_cli("rasterize " + stl + " --sagittal-mri --like " + mask.string() + " -o x.nii.gz").exit_code == 2);
  CHECK(run_cli("rasterize " + stl + " --sagittal-mri --labels 1,2 -o x.nii.gz").exit_code == 2);
  CHECK(run_cli("rasterize /no/such.stl --sagittal-mri -o " + (dir / "y.nii.gz").string()).exit_code == 1);
  // An output that is also an input is refused even with --force.
  CHECK(run_cli("rasterize " + stl + " --like " + mask.string() + " --force -o " + mask.string()).exit_code == 1);
  fs::remove_all(dir);
}
