// The phantom generator (issue 4): topology, non-overlap, volume ranges, image geometry,
// rasterisation against the true surfaces read back from disk, determinism, splits, noise.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <limits>
#include <map>

#include <Eigen/Dense>

#include "common/error.h"
#include "common/file_io.h"
#include "common/parallel.h"
#include "geometry/inside.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "geometry/self_intersection.h"
#include "recon/phantom/cohort.h"
#include "recon/phantom/phantom.h"

namespace fs = std::filesystem;
using namespace pm::phantom;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_phantom_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  return dir;
}

// Subjects shared by several tests (generation is the expensive part).
const Subject& subject(int index, NoiseLevel noise = NoiseLevel::none) {
  static std::map<std::pair<int, int>, Subject> cache;
  auto key = std::make_pair(index, static_cast<int>(noise));
  auto it = cache.find(key);
  if (it == cache.end()) {
    PhantomOptions o;
    o.noise = noise;
    it = cache.emplace(key, generate_subject(11, index, o)).first;
  }
  return it->second;
}

pm::geo::Mesh concatenate(const pm::geo::Mesh& a, const pm::geo::Mesh& b) {
  pm::geo::Mesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

}  // namespace

TEST_CASE("star shape: volume of a plain ellipsoid, radius along the axes") {
  StarShape s(Eigen::Vector3d(1, 2, 3), Eigen::Matrix3d::Identity(), Eigen::Vector3d(30, 20, 10), {});
  CHECK(s.volume() == doctest::Approx(4.0 / 3.0 * M_PI * 30 * 20 * 10).epsilon(1e-4));
  CHECK(s.radius(Eigen::Vector3d(0, 1, 0)) == doctest::Approx(20));
  CHECK(s.value(Eigen::Vector3d(1, 2, 13)) == doctest::Approx(0).scale(1));
  CHECK(s.value(Eigen::Vector3d(1, 2, 3)) < 0);
  const pm::geo::Mesh m = mesh_implicit(s, 1.0);
  CHECK(is_closed_genus0_outward(m));
  CHECK(pm::geo::signed_volume(m) == doctest::Approx(s.volume()).epsilon(0.01));
  CHECK_THROWS_AS(StarShape(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 1), {}),
                  pm::InputError);
}

TEST_CASE("swept tube: a straight capsule has the volume of a cylinder plus a sphere") {
  const int K = 61;
  pm::geo::MatX3d C(K, 3);
  for (int i = 0; i < K; ++i) C.row(i) << 0, 0, i;  // 60 mm along z
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(K, 10.0);
  SweptTube tube(C, r, r, 10.0, 10.0);
  const double expected = M_PI * 100 * 60 + 4.0 / 3.0 * M_PI * 1000;
  CHECK(tube.volume_estimate() == doctest::Approx(expected).epsilon(1e-9));
  CHECK(tube.length() == doctest::Approx(80));
  CHECK(tube.value(Eigen::Vector3d(10, 0, 30)) == doctest::Approx(0).scale(1));
  CHECK(tube.value(Eigen::Vector3d(0, 0, 70)) == doctest::Approx(0).scale(1));
  CHECK(tube.value(Eigen::Vector3d(0, 0, -10)) == doctest::Approx(0).scale(1));
  const pm::geo::Mesh m = mesh_implicit(tube, 0.8);
  CHECK(is_closed_genus0_outward(m));
  CHECK(pm::geo::signed_volume(m) == doctest::Approx(expected).epsilon(0.01));
  CHECK_THROWS_AS(SweptTube(C.topRows(1), r.head(1), r.head(1), 1, 1), pm::InputError);
}

TEST_CASE("phantom organs: closed genus-0 2-manifolds, outward, dense, no self-intersection") {
  for (int index = 0; index < 3; ++index) {
    const Subject& s = subject(index);
    for (Organ o : kOrgans) {
      CAPTURE(index);
      CAPTURE(organ_name(o));
      const pm::geo::Mesh& m = s.surfaces[int(o)];
      const pm::geo::MeshReport r = pm::geo::check_mesh(m);
      CHECK(r.boundary_edges == 0);
      CHECK(r.non_manifold_edges == 0);
      CHECK(r.non_manifold_vertices == 0);
      CHECK(r.components == 1);
      CHECK(r.genus == 0);
      CHECK(r.outward);
      CHECK(r.self_intersections.empty());
      CHECK(r.fe_ready());
      CHECK(m.F.rows() >= 10000);
      CHECK(pm::geo::signed_volume(m) / 1000.0 == doctest::Approx(s.volume_ml[int(o)]));
    }
  }
}

TEST_CASE("phantom organs never overlap: no triangle of one meets a triangle of another") {
  for (int index = 0; index < 3; ++index) {
    const Subject& s = subject(index);
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b) {
        CAPTURE(index);
        CAPTURE(a);
        CAPTURE(b);
        CHECK(pm::geo::self_intersections(concatenate(s.surfaces[a], s.surfaces[b])).empty());
      }
    for (double c : s.clearance_mm) CHECK(c >= 0.5);
    // The label map shows each organ where its own voxelisation does.
    const auto& L = s.clean_labels;
    for (int a = 0; a < 3; ++a) {
      const pm::geo::Mask m = pm::geo::voxelize(s.surfaces[a], L.dims, L.voxel_to_world, {PhantomOptions{}.supersample});
      for (int b = a + 1; b < 3; ++b) {
        const pm::geo::Mask n = pm::geo::voxelize(s.surfaces[b], L.dims, L.voxel_to_world, {PhantomOptions{}.supersample});
        long long both = 0;
        for (std::size_t v = 0; v < m.size(); ++v) both += m.data[v] && n.data[v];
        CHECK(both == 0);
      }
    }
  }
}

TEST_CASE("phantom volumes and dimensions stay inside the documented ranges (10 subjects)") {
  PhantomOptions o;
  o.mri.max_obliquity_deg = 0;
  bool any_fibroid = false, any_retroverted = false;
  double bl_lo = 1e9, bl_hi = 0;
  for (int index = 0; index < 10; ++index) {
    const Subject s = index < 3 ? subject(index) : generate_subject(11, index, o);
    CAPTURE(index);
    CHECK(s.volume_ml[0] >= 50.0);
    CHECK(s.volume_ml[0] <= 500.0);
    CHECK(s.volume_ml[1] >= 40.0);
    CHECK(s.volume_ml[1] <= 120.0);
    // Rectum: length 10-16 cm, radius 12.5-25 mm: pi 12.5^2 100 mm^3 .. pi 25^2 160 mm^3.
    CHECK(s.volume_ml[2] >= 40.0);
    CHECK(s.volume_ml[2] <= 320.0);
    CHECK(s.params.rectum.length_mm >= 100.0);
    CHECK(s.params.rectum.length_mm <= 160.0);
    const SweptTube rectum = make_rectum(s.params.rectum);
    CHECK(rectum.length() == doctest::Approx(s.params.rectum.length_mm).epsilon(0.002));
    for (Eigen::Index i = 0; i < rectum.centreline().rows(); ++i) {
      CHECK(2 * rectum.half_n(int(i)) >= 25.0 - 1e-9);
      CHECK(2 * rectum.half_b(int(i)) <= 50.0 + 1e-9);
    }
    // Anatomical order: bladder anterior to the rectum, uterus above the bladder's base.
    const Eigen::Vector3d cb = s.surfaces[0].V.colwise().mean(), cu = s.surfaces[1].V.colwise().mean(),
                          cr = s.surfaces[2].V.colwise().mean();
    CHECK(cb.y() > cr.y());
    CHECK(cu.y() > cr.y() - 30.0);
    CHECK(cu.z() > s.surfaces[0].V.col(2).minCoeff());
    // Partial volume with an odd supersampling (no 50 % ties) keeps the mask volume unbiased.
    for (int o = 0; o < 3; ++o) {
      const long long n = std::count(s.clean_labels.data.begin(), s.clean_labels.data.end(), o + 1);
      CHECK(n * s.clean_labels.voxel_volume() / 1000.0 == doctest::Approx(s.volume_ml[o]).epsilon(0.02));
    }
    any_fibroid = any_fibroid || s.params.uterus.fibroid;
    any_retroverted = any_retroverted || s.params.uterus.version_deg < 0;
    bl_lo = std::min(bl_lo, s.volume_ml[0]);
    bl_hi = std::max(bl_hi, s.volume_ml[0]);
  }
  CHECK(bl_hi > 2 * bl_lo);  // the filling varies
  CHECK((any_fibroid || any_retroverted));
}

TEST_CASE("sagittal MRI grid: 0.70 mm x 0.70 mm x 5 mm, 344 x 262, PIL, covers the organs") {
  const Subject& s = subject(0);
  const auto& L = s.clean_labels;
  CHECK(L.dims[0] == 344);
  CHECK(L.dims[1] == 262);
  const Eigen::Vector3d sp = L.spacing();
  CHECK(sp.x() == double(float(240.0 / 344.0)));
  CHECK(sp.y() == double(float(240.0 / 344.0)));
  CHECK(sp.z() == 5.0);
  CHECK(pm::geo::orientation_code(L.voxel_to_world) == "PIL");
  const Eigen::Matrix4d inv = L.voxel_to_world.inverse();
  for (const auto& m : s.surfaces)
    for (Eigen::Index v = 0; v < m.V.rows(); v += 97) {
      const Eigen::Vector4d ijk = inv * Eigen::Vector4d(m.V(v, 0), m.V(v, 1), m.V(v, 2), 1.0);
      for (int a = 0; a < 3; ++a) {
        CHECK(ijk[a] > 0.5);
        CHECK(ijk[a] < L.dims[a] - 1.5);
      }
    }
  // Obliquity: the grid is rotated by at most the maximum.
  pm::Rng rng(5);
  SagittalMriOptions o;
  o.max_obliquity_deg = 5.0;
  const ImageGrid g = sagittal_mri_grid({&s.surfaces[0]}, o, rng);
  const Eigen::Matrix3d R = g.voxel_to_world.topLeftCorner<3, 3>() *
                            Eigen::Vector3d(344 / 240.0, 344 / 240.0, 0.2).asDiagonal();
  Eigen::Matrix3d R0;
  R0 << 0, 0, -1, -1, 0, 0, 0, -1, 0;
  const double cos_angle = ((R0.transpose() * R).trace() - 1.0) / 2.0;
  CHECK(cos_angle < 1.0 - 1e-8);
  CHECK(cos_angle >= std::cos(5.0 * M_PI / 180.0) - 1e-6);
}

TEST_CASE("cohort on disk: exact affine, native DSC 1 against the true STL read back, manifest") {
  const fs::path dir = temp_dir("cohort");
  CohortOptions o;
  o.subjects = 2;
  o.seed = 11;
  o.phantom.noise = NoiseLevel::mild;
  o.phantom.mri.max_obliquity_deg = 4.0;
  const pm::Json manifest = write_cohort(dir.string(), o);
  for (const char* f : {"cohort.json", "cohort.csv", "P000/labels.nii.gz", "P000/labels_clean.nii.gz", "P000/bladder.stl",
                        "P000/uterus.stl", "P000/rectum.stl", "P000/params.json", "P001/rectum.stl"})
    CHECK(fs::exists(dir / f));
  const pm::geo::LabelMap clean = pm::geo::read_label_map((dir / "P001/labels_clean.nii.gz").string());
  const pm::geo::LabelMap noisy = pm::geo::read_label_map((dir / "P001/labels.nii.gz").string());
  const pm::geo::NiftiInfo info = pm::geo::read_nifti_info((dir / "P001/labels.nii.gz").string());
  CHECK(info.sform_code > 0);
  CHECK(info.qform_code > 0);
  CHECK((info.sform - info.qform).cwiseAbs().maxCoeff() < 1e-4);
  const Eigen::Vector3d sp = clean.spacing();
  CHECK(sp.x() == doctest::Approx(240.0 / 344.0).epsilon(1e-7));
  CHECK(sp.z() == doctest::Approx(5.0).epsilon(1e-7));
  CHECK(clean.data != noisy.data);
  for (Organ organ : kOrgans) {
    CAPTURE(organ_name(organ));
    const pm::geo::Mesh m = pm::geo::read_mesh((dir / "P001" / (std::string(organ_name(organ)) + ".stl")).string());
    CHECK(pm::geo::check_mesh(m).genus == 0);
    const pm::geo::Mask v = pm::geo::voxelize(m, clean.dims, clean.voxel_to_world, {PhantomOptions{}.supersample});
    const int label = int(organ) + 1;
    long long both = 0, a = 0, b = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const bool x = v.data[i] != 0, y = clean.data[i] == label;
      both += x && y;
      a += x;
      b += y;
    }
    CHECK(a > 1000);
    CHECK(2.0 * both / double(a + b) == 1.0);
  }
  const pm::Bytes csv = pm::read_file((dir / "cohort.csv").string());
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 3);
  CHECK(manifest.dump(-1).find("\"split_sizes\": {\"train\": 2, \"val\": 0, \"test\": 0}") != std::string::npos);
  // Existing outputs are refused, unless overwrite is allowed.
  CHECK_THROWS_AS(write_cohort(dir.string(), o), pm::FileError);
  CohortOptions none;
  none.subjects = 0;
  CHECK_THROWS_AS(write_cohort(dir.string(), none), pm::InputError);
  fs::remove_all(dir);
}

TEST_CASE("cohort bytes depend only on the seed, not on the thread count") {
  const fs::path a = temp_dir("det_a"), b = temp_dir("det_b"), c = temp_dir("det_c");
  CohortOptions o;
  o.subjects = 2;
  o.seed = 3;
  o.phantom.noise = NoiseLevel::strong;
  {
    pm::ThreadLimit one(1);
    write_cohort(a.string(), o);
  }
  write_cohort(b.string(), o);
  o.seed = 4;
  write_cohort(c.string(), o);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    CAPTURE(rel.string());
    CHECK(pm::read_file(e.path().string()) == pm::read_file((b / rel).string()));
    ++files;
  }
  CHECK(files == 2 * 6 + 2);
  CHECK(pm::read_file((a / "P000/labels.nii.gz").string()) != pm::read_file((c / "P000/labels.nii.gz").string()));
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(c);
}

TEST_CASE("splits: 75/5/20 by largest remainder, a seeded permutation") {
  CHECK(split_sizes(100) == std::array<int, 3>{75, 5, 20});
  CHECK(split_sizes(7) == std::array<int, 3>{5, 0, 2});
  CHECK(split_sizes(1) == std::array<int, 3>{1, 0, 0});
  CHECK(split_sizes(20) == std::array<int, 3>{15, 1, 4});
  for (int n : {1, 7, 20, 100, 333}) {
    const auto sizes = split_sizes(n);
    CHECK(sizes[0] + sizes[1] + sizes[2] == n);
    const std::vector<Split> s = assign_splits(n, 9);
    CHECK(std::count(s.begin(), s.end(), Split::train) == sizes[0]);
    CHECK(std::count(s.begin(), s.end(), Split::val) == sizes[1]);
    CHECK(std::count(s.begin(), s.end(), Split::test) == sizes[2]);
    CHECK(assign_splits(n, 9) == s);
  }
  CHECK(assign_splits(100, 1) != assign_splits(100, 2));
  CHECK(subject_id(7, 100) == "P007");
  CHECK(subject_id(7, 5000) == "P0007");
}

TEST_CASE("segmentation noise changes the mask, not the surfaces, and stays near the boundary") {
  const Subject& clean = subject(0);
  const Subject& mild = subject(0, NoiseLevel::mild);
  const Subject& strong = subject(0, NoiseLevel::strong);
  for (int o = 0; o < 3; ++o) {
    CHECK(mild.surfaces[o].V == clean.surfaces[o].V);
    CHECK(strong.surfaces[o].F == clean.surfaces[o].F);
  }
  CHECK(mild.clean_labels.data == clean.labels.data);
  long long organ = 0, changed_mild = 0, changed_strong = 0;
  for (std::size_t v = 0; v < clean.labels.size(); ++v) {
    organ += clean.labels.data[v] != 0;
    changed_mild += mild.labels.data[v] != clean.labels.data[v];
    changed_strong += strong.labels.data[v] != clean.labels.data[v];
  }
  CHECK(changed_mild > 0);
  CHECK(changed_strong > changed_mild);
  CHECK(changed_mild < organ / 10);
  CHECK(changed_strong < organ / 4);

  // Jitter alone: a changed voxel takes a label found within one voxel in-plane.
  SegmentationNoise jitter_only;
  jitter_only.jitter = 1.0;
  pm::Rng rng(2);
  const pm::geo::LabelMap& L = clean.labels;
  const pm::geo::LabelMap J = add_segmentation_noise(L, jitter_only, rng);
  long long changed = 0;
  bool near = true;
  for (int k = 0; k < L.dims[2]; ++k)
    for (int j = 1; j + 1 < L.dims[1]; ++j)
      for (int i = 1; i + 1 < L.dims[0]; ++i) {
        if (J.at(i, j, k) == L.at(i, j, k)) continue;
        ++changed;
        bool found = false;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) found = found || L.at(i + di, j + dj, k) == J.at(i, j, k);
        near = near && found;
      }
  CHECK(changed > 0);
  CHECK(near);
  SegmentationNoise bad;
  bad.jitter = 2.0;
  CHECK_THROWS_AS(add_segmentation_noise(L, bad, rng), pm::InputError);
}

TEST_CASE("sagittal MRI grid: slices beyond max_voxels and non-finite vertices are refused") {
  pm::geo::Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 10, 0, 0, 0, 10, 0, 0, 0, 10;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  pm::Rng rng(1);
  SagittalMriOptions o;
  const ImageGrid g = sagittal_mri_grid({&m}, o, rng);
  const double voxels = double(g.dims[0]) * g.dims[1] * g.dims[2];
  o.max_voxels = voxels;
  CHECK(sagittal_mri_grid({&m}, o, rng).dims == g.dims);
  o.max_voxels = voxels - 1;
  CHECK_THROWS_AS(sagittal_mri_grid({&m}, o, rng), pm::LimitError);
  o = SagittalMriOptions{};
  m.V(1, 0) = 2e5;  // 200 m left-right, the slice axis: 40000 slices
  CHECK_THROWS_AS(sagittal_mri_grid({&m}, o, rng), pm::LimitError);
  m.V(1, 0) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(sagittal_mri_grid({&m}, o, rng), pm::InputError);
}
