// The bad-input matrix: hostile but fair command lines through every subcommand. Each must exit
// with its category (1 bad input, 2 usage), print one line on stderr naming the file or option,
// and leave the folder exactly as it found it (listing and checksums before and after).
#include <doctest/doctest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>

#include "common/file_io.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "tests/support/run.h"
#include "tests/support/snapshot.h"

namespace fs = std::filesystem;
using pm::Bytes;
using pm::test::run_command;

namespace {

struct Workdir {
  fs::path path = fs::temp_directory_path() / ("pelvimesh_test_cli_bad_input_" + std::to_string(::getpid()));
  Workdir() {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Workdir() { fs::remove_all(path); }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

// A blob (label 1) and a separate smaller one (label 2) on 1 x 1 x 3 mm voxels.
pm::geo::LabelMap two_organs() {
  Eigen::Matrix4d affine = Eigen::Matrix4d::Identity();
  affine.diagonal() << 1.0, 1.0, 3.0, 1.0;
  pm::geo::LabelMap m({40, 30, 14}, affine, 0);
  for (int k = 0; k < 14; ++k)
    for (int j = 0; j < 30; ++j)
      for (int i = 0; i < 40; ++i) {
        const double a = (i - 13.0) / 9.0, b = (j - 15.0) / 9.0, c = (k - 7.0) / 4.0;
        const double d = (i - 31.0) / 5.0, e = (j - 15.0) / 5.0, f = (k - 7.0) / 3.0;
        if (a * a + b * b + c * c < 1.0) m.at(i, j, k) = 1;
        else if (d * d + e * e + f * f < 1.0) m.at(i, j, k) = 2;
      }
  return m;
}

pm::geo::Mesh sphere(double radius, const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  pm::geo::Mesh m = pm::geo::icosphere(2);
  m.V *= radius;
  m.V.rowwise() += centre.transpose();
  return m;
}

// A NIfTI-1 header declaring dims x datatype code with `payload` bytes of data after it.
Bytes nifti_header(std::array<std::int16_t, 3> dims, std::int16_t datatype, std::size_t payload) {
  Bytes b(352 + payload, 0);
  auto put = [&](std::size_t at, auto v) { std::memcpy(b.data() + at, &v, sizeof v); };
  put(0, std::int32_t{348});
  put(40, std::int16_t{3});
  for (int d = 0; d < 3; ++d) put(42 + 2 * d, dims[d]);
  for (int d = 3; d < 7; ++d) put(42 + 2 * d, std::int16_t{1});
  put(70, datatype);
  for (int d = 0; d < 8; ++d) put(76 + 4 * d, 1.0f);
  put(108, 352.0f);
  std::memcpy(b.data() + 344, "n+1\0", 4);
  return b;
}

void make_inputs(const Workdir& w) {
  using namespace pm::geo;
  const LabelMap organs = two_organs();
  write_label_map(w / "mask.nii.gz", organs);
  write_label_map(w / "empty.nii.gz", LabelMap(organs.dims, organs.voxel_to_world, 0));
  LabelMap thin = organs;  // 0.01 x 0.01 x 50 mm voxels: ~5000 interpolated slices per gap
  thin.voxel_to_world.diagonal() << 0.01, 0.01, 50.0, 1.0;
  write_label_map(w / "thin.nii.gz", thin);
  LabelMap huge = organs;  // a sform scaled by 1e38: a grid far beyond a body in mm
  huge.voxel_to_world.diagonal() << 1e38, 1e38, 1e38, 1.0;
  write_label_map(w / "huge_sform.nii.gz", huge);
  pm::write_file_atomic(w / "declared.nii", nifti_header({1024, 1024, 1024}, 4, 64));  // 2 GiB declared
  const Bytes whole = pm::read_file(w / "mask.nii.gz");
  pm::write_file_atomic(w / "truncated.nii.gz", Bytes(whole.begin(), whole.begin() + whole.size() / 2));
  pm::write_file_atomic(w / "notnifti.nii.gz", std::string("this is not an image\n"));
  pm::write_file_atomic(w / "inputs.json", std::string("{}\n"));
  pm::write_file_atomic(w / "a_file", std::string("not a folder\n"));

  write_mesh(w / "sphere.stl", sphere(10.0));
  write_mesh(w / "sphere.vtk", sphere(10.0));
  write_mesh(w / "overlap.stl", sphere(10.0, {5.0, 0.0, 0.0}));
  Mesh far = sphere(10.0);
  far.V *= 1e35;  // coordinates of 1e36 mm
  write_mesh(w / "far.stl", far);
  Mesh longest = sphere(10.0);
  longest.V.col(0) *= 1e4;  // 200 m along left-right, the slice axis of the sagittal grid
  write_mesh(w / "long.stl", longest);
  Mesh open = sphere(10.0);  // the upper half only
  std::vector<int> kept;
  for (int f = 0; f < open.F.rows(); ++f)
    if (open.V(open.F(f, 0), 2) + open.V(open.F(f, 1), 2) + open.V(open.F(f, 2), 2) > 0) kept.push_back(f);
  MatX3i F(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t k = 0; k < kept.size(); ++k) F.row(static_cast<Eigen::Index>(k)) = open.F.row(kept[k]);
  open.F = F;
  write_mesh(w / "open.stl", open);
  Mesh folded = sphere(10.0);  // one vertex pushed through the opposite side
  folded.V.row(0) = -1.5 * folded.V.row(0);
  write_mesh(w / "selfint.stl", folded);
  pm::write_file_atomic(w / "nan.obj", std::string("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"));
  pm::write_file_atomic(w / "corrupt.stl", std::string("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n"));
}

struct Case {
  const char* args;    // run in the work folder
  int exit_code;
  const char* names;   // what the error line must name (a file or an option)
};

// Forty-odd kinds of bad input, every subcommand, every group of issue #14.
const Case cases[] = {
    // surface
    {"surface empty.nii.gz -o out.stl", 1, "empty.nii.gz: no labels"},
    {"surface mask.nii.gz -o out.stl", 2, "choose one with --label"},
    {"surface mask.nii.gz --label 1 -o out.stl --json out.stl", 2, "--json: out.stl: expected a .json"},
    {"fit mask.nii.gz --label 1 -o out.stl --tetra m.msh --json q.json --tetra-quality q.json", 2,
     "--tetra-quality: q.json is also the output of --json"},
    {"surface mask.nii.gz --label 0 -o out.stl", 2, "--label: label 0 is the background"},
    {"surface mask.nii.gz --label 1 --interpolate --factor -1 -o out.stl", 2, "--factor: must be >= 0"},
    {"surface thin.nii.gz --label 1 --interpolate -o out.stl", 1, "raise it with --max-voxels"},
    {"surface mask.nii.gz --label 1 --interpolate --factor 100000 -o out.stl", 1, "raise it with --max-voxels"},
    {"surface huge_sform.nii.gz --label 1 -o out.stl", 1, "huge_sform.nii.gz: the voxel-to-world affine puts the grid's corners up to 3.9e+39 mm"},
    {"surface mask.nii.gz --label 1 -o out.nii.gz", 2, "-o: out.nii.gz: expected a .stl"},
    {"surface mask.nii.gz --label 1 -o out.stl --json out.txt", 2, "--json: out.txt: expected a .json"},
    {"surface declared.nii --label 1 -o out.stl", 1, "declared.nii: the header declares 2048 MiB"},
    {"surface truncated.nii.gz --label 1 -o out.stl", 1, "truncated.nii.gz: truncated gzip data"},
    {"surface notnifti.nii.gz --label 1 -o out.stl", 1, "notnifti.nii.gz: not a NIfTI file"},
    {"surface missing.nii.gz --label 1 -o out.stl", 1, "missing.nii.gz: cannot open"},
    {"surface mask.nii.gz --label 1 --threads -1 -o out.stl", 2, "--threads: must be >= 0"},
    {"surface mask.nii.gz --label 7 -o out.stl", 1, "label 7 is absent"},
    {"surface mask.nii.gz --label 1 -o nodir/out.stl", 1, "nodir/out.stl: folder"},
    {"surface mask.nii.gz --label 1 -o sphere.stl", 1, "sphere.stl: already exists (use --force"},
    // fit
    {"fit mask.nii.gz --label 1 --lr inf -o out.stl", 2, "--lr: expected a finite number"},
    {"fit mask.nii.gz --label 1 --edge-weight nan -o out.stl", 2, "--edge-weight: expected a finite number"},
    {"fit mask.nii.gz --label 1 --laplacian-weight -100 -o out.stl", 2, "--laplacian-weight: must be >= 0"},
    {"fit mask.nii.gz --label 1 --polish -5 -o out.stl", 2, "--polish: must be >= 0"},
    {"fit mask.nii.gz --label 1 --template-level 9 -o out.stl", 2, "--template-level: must be in [1, 6]"},
    {"fit mask.nii.gz --label 1 -o out.stl --log out.stl", 2, "--log: out.stl: expected a .csv"},
    {"fit mask.nii.gz --label 1 -o out.stl --log log.csv --json log.csv", 2, "--json: log.csv: expected a .json"},
    {"fit mask.nii.gz --label 1 -o out.stl --tetra-quality q.json", 2, "--tetra-quality needs --tetra"},
    {"fit empty.nii.gz --label 1 -o out.stl", 1, "empty.nii.gz: label 1 is absent"},
    {"fit mask.nii.gz --labels a=1,b=1 --out-dir fitted --iterations 5 --template-level 2 --tetra model.msh", 1,
     "intersect"},
    {"fit mask.nii.gz --label 1 --out-dir fitted --json fitted/fit.json --iterations 5 --template-level 2 "
     "--tetra model.msh --max-elements 10",
     1, "raise it with --max-elements"},
    // tetra
    {"tetra open.stl -o model.msh", 1, "open.stl: not closed"},
    {"tetra selfint.stl -o model.msh", 1, "selfint.stl: self-intersecting"},
    {"tetra sphere.stl -o model.msh --size 0.001", 1, "raise it with --max-elements"},
    {"tetra far.stl -o model.msh", 1, "far.stl: coordinates up to"},
    {"tetra sphere.stl -o model.stl", 2, "-o: model.stl: expected a .msh"},
    {"tetra sphere.stl overlap.stl -o model.msh", 1, "intersect"},
    {"tetra sphere.stl -o model.msh --optimize-threshold 2", 2, "--optimize-threshold: must be in [0, 1]"},
    {"tetra nan.obj -o model.msh", 1, "nan.obj"},
    {"tetra corrupt.stl -o model.msh", 1, "corrupt.stl"},
    {"tetra sphere.vtk -o sphere.vtk --force", 1, "sphere.vtk: is also an input"},
    // rasterize
    {"rasterize sphere.stl --sagittal-mri -o o.stl", 2, "-o: o.stl: expected a .nii"},
    {"rasterize open.stl --sagittal-mri -o o.nii.gz", 1, "open.stl: not closed"},
    {"rasterize selfint.stl --sagittal-mri -o o.nii.gz", 1, "selfint.stl: self-intersecting"},
    {"rasterize far.stl --sagittal-mri -o o.nii.gz", 1, "far.stl: coordinates up to"},
    {"rasterize long.stl --sagittal-mri -o o.nii.gz", 1, "raise it with --max-voxels"},
    {"rasterize sphere.stl --like declared.nii -o o.nii.gz", 1, "raise it with --max-image-mb"},
    {"rasterize sphere.stl --sagittal-mri --supersample 0 -o o.nii.gz", 2, "--supersample: must be in [1, 16]"},
    // info
    {"info declared.nii", 1, "declared.nii: the header declares"},
    {"info mask.nii.gz inputs.json --json inputs.json --force", 1, "inputs.json: is also an input"},
    {"info mask.nii.gz --json", 2, "--json needs a value"},
    {"info drawing.xyz", 1, "drawing.xyz"},
    // phantom
    {"phantom -n 0 -o cohort", 2, "--subjects: must be in [1, 100000]"},
    {"phantom -n 1 -o a_file", 1, "a_file: exists and is not a directory"},
    {"phantom -n 1 -o cohort --obliquity 20", 2, "--obliquity: must be in [0, 15]"},
    // demo
    {"demo --out-dir shown --input empty.nii.gz", 1, "empty.nii.gz: no labels"},
    {"demo --out-dir shown --threads -3", 2, "--threads: must be >= 0"},
    {"demo --out-dir shown --input mask.nii.gz --labels a=0", 2, "--labels: label 0 is the background"},
    {"demo --out-dir shown --input mask.nii.gz --labels a=1,b=1", 2, "--labels: label 1 given to 'a' and 'b'"},
    {"fit thin.nii.gz --label 1 -o out.stl --iterations 5", 1, "thin.nii.gz: the slice interpolation"},
    // reconstruct
    {"reconstruct mask.nii.gz --labels bladder=1 --out-dir rec --iterations -1", 2, "--iterations: must be >= 0"},
    {"reconstruct mask.nii.gz --labels bladder=1 --out-dir rec --log-every 0", 2, "--log-every: must be >= 1"},
    {"reconstruct mask.nii.gz --labels bladder=1 --out-dir rec --tetra rec.stl", 2, "--tetra: rec.stl: expected a .msh"},
    {"reconstruct mask.nii.gz --labels bladder=1 --out-dir rec --iterations 0 --tetra model.msh --max-elements 10", 1,
     "raise it with --max-elements"},
    {"reconstruct thin.nii.gz --labels bladder=1 --out-dir rec", 1, "raise it with --max-voxels"},
    {"reconstruct declared.nii --labels bladder=1 --out-dir rec", 1, "declared.nii: the header declares 2048 MiB"},
    {"reconstruct mask.nii.gz --labels bladder=0 --out-dir rec", 2, "--labels: label 0 is the background"},
    {"reconstruct mask.nii.gz --labels bladder=1 --out-dir a_file", 1, "a_file: exists and is not a directory"},
    {"reconstruct mask.nii.gz --labels bladder=1 --out-dir rec --model inputs.json", 1, "inputs.json: not a pelvimesh"},
    {"reconstruct empty.nii.gz --labels bladder=1 --out-dir rec", 1, "empty.nii.gz"},
    // train
    {"train cohort -o m.pmw --quick --batch 0", 2, "--batch: must be >= 1"},
    {"train cohort -o m.pmw --quick --lr-stage1 nan", 2, "--lr-stage1: expected a finite number"},
    {"train cohort -o m.pmw --quick --epochs-stage1 -5", 2, "--epochs-stage1: must be >= 0"},
    {"train cohort -o m.pmw --quick", 1, "cohort: cannot open"},
    {"train inputs.json -o m.pmw --quick", 1, "inputs.json"},
};

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// Peak resident memory (KiB) of one command, from wait4() on it alone.
long peak_rss_kib(const std::string& command) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", (command + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  rusage usage{};
  ::wait4(pid, &status, 0, &usage);
  return usage.ru_maxrss;
}

}  // namespace

TEST_CASE("bad input through the CLI: right exit code, one line naming the file or option, nothing changed on disk") {
  Workdir w;
  make_inputs(w);
  CHECK(std::size(cases) >= 40);
  const std::string cli = std::string("cd ") + w.path.string() + " && " + PELVIMESH_CLI + " ";
  for (const Case& c : cases) {
    const std::string args = c.args;
    const auto before = pm::test::snapshot(w.path.string());
    const auto r = run_command(cli + args);
    CAPTURE(args);
    CAPTURE(r.err);
    CHECK(r.exit_code == c.exit_code);
    CHECK(lines(r.err) == 1);
    CHECK_MESSAGE(r.err.find(c.names) != std::string::npos, r.err);
    CHECK(r.err.find("internal error") == std::string::npos);
    CHECK(pm::test::snapshot_diff(before, pm::test::snapshot(w.path.string())) == "");
  }
}

TEST_CASE("the same inputs pass where they are fine: --allow-open, raised limits") {
  Workdir w;
  make_inputs(w);
  const std::string cli = std::string("cd ") + w.path.string() + " && " + PELVIMESH_CLI + " ";
  const auto open = run_command(cli + "rasterize open.stl --sagittal-mri --allow-open -o open.nii.gz");
  CHECK(open.exit_code == 0);
  CHECK(open.err.find("open.stl: not closed") != std::string::npos);
  CHECK(fs::exists(w / "open.nii.gz"));
  // A 10 mm sphere: ~2.8e5 tets estimated at 0.5 mm, ~4400 at 2 mm.
  const auto fine = run_command(cli + "tetra sphere.stl -o model.msh --size 0.5 --max-elements 1e5");
  CHECK(fine.exit_code == 1);
  CHECK(fine.err.find("about 274722 tetrahedra") != std::string::npos);
  CHECK(fine.err.find("raise it with --max-elements") != std::string::npos);
  CHECK(run_command(cli + "tetra sphere.stl -o model.msh --size 2 --max-elements 1e5").exit_code == 0);
  CHECK(fs::exists(w / "model.msh"));
  // With a factor of its own, the interpolation of the thin slices stays within the limit.
  CHECK(run_command(cli + "surface thin.nii.gz --label 2 --interpolate --factor 40 -o thin.stl").exit_code == 0);
}

TEST_CASE("info on a gzip bomb reads the declared image only: peak memory stays near the declared size") {
  Workdir w;
  // A valid 40 x 30 x 14 image, then 256 MiB of zeros as more gzip members (~260 KB on disk).
  pm::geo::write_label_map(w / "image.nii", two_organs());
  Bytes bomb = pm::gzip(pm::read_file(w / "image.nii"));
  const Bytes zeros = pm::gzip(Bytes(std::size_t{1} << 20, 0), 9);
  for (int m = 0; m < 256; ++m) bomb.insert(bomb.end(), zeros.begin(), zeros.end());
  pm::write_file_atomic(w / "bomb.nii.gz", bomb);
  const auto r = run_command(std::string(PELVIMESH_CLI) + " info " + (w / "bomb.nii.gz"));
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("1: ") != std::string::npos);
  CHECK(r.out.find("goes on past the voxels") != std::string::npos);
  // Against the same command on the plain image: the bomb adds less than 16 MiB (it would add
  // 256 MiB if inflated whole).
  const long plain = peak_rss_kib(std::string(PELVIMESH_CLI) + " info " + (w / "image.nii"));
  const long bombed = peak_rss_kib(std::string(PELVIMESH_CLI) + " info " + (w / "bomb.nii.gz"));
  MESSAGE("peak RSS of info: plain " << plain << " KiB, bomb " << bombed << " KiB");
  CHECK(bombed < plain + 16 * 1024);
}

// Out of memory names the input and the allocation: a 1024 x 1024 x 512 uint8 image (512 MiB,
// within the 1 GiB cap) read as an int32 label map (2 GiB) under a 1.9 GiB address-space limit.
// Not under AddressSanitizer, which reserves far more address space than that.
#if !defined(__SANITIZE_ADDRESS__)
TEST_CASE("out of memory: one line naming the file and the allocation, nothing written") {
  Workdir w;
  Bytes file = pm::gzip(nifti_header({1024, 1024, 512}, 2, 0));
  const Bytes zeros = pm::gzip(Bytes(std::size_t{1} << 24, 0), 9);  // 16 MiB of voxels per member
  for (int m = 0; m < 32; ++m) file.insert(file.end(), zeros.begin(), zeros.end());
  pm::write_file_atomic(w / "large.nii.gz", file);
  const auto before = pm::test::snapshot(w.path.string());
  const auto r = run_command("cd " + w.path.string() + " && ulimit -v 2000000 && " + PELVIMESH_CLI +
                             " surface large.nii.gz --label 1 -o out.stl");
  CAPTURE(r.err);
  CHECK(r.exit_code == 1);
  CHECK(lines(r.err) == 1);
  CHECK(r.err.find("large.nii.gz: out of memory allocating the label map") != std::string::npos);
  CHECK(pm::test::snapshot_diff(before, pm::test::snapshot(w.path.string())) == "");
}
#endif
