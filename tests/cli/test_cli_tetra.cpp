// `pelvimesh tetra` as a user runs it.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "common/file_io.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "tests/support/run.h"

namespace fs = std::filesystem;
using pm::test::run_cli;

namespace {

fs::path temp_dir() {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_cli_tetra_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string sphere_file(const fs::path& dir, const std::string& name, double radius, double x) {
  pm::geo::Mesh m = pm::geo::icosphere(2);
  m.V *= radius;
  m.V.col(0).array() += x;
  const std::string path = (dir / name).string();
  pm::geo::write_mesh(path, m);
  return path;
}

std::string text_of(const fs::path& p) {
  const pm::Bytes b = pm::read_file(p.string());
  return std::string(b.begin(), b.end());
}

}  // namespace

TEST_CASE("pelvimesh tetra: two organs to .msh/.vtk/.inp with a quality JSON; refusals") {
  const fs::path dir = temp_dir();
  const std::string a = sphere_file(dir, "bladder.stl", 5.0, 0.0);
  const std::string b = sphere_file(dir, "rectum.stl", 4.0, 12.0);
  const fs::path model = dir / "model.msh", quality = dir / "q.json";
  const auto r = run_cli("tetra " + a + " " + b + " -o " + model.string() + " --quality " + quality.string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("inverted") != std::string::npos);
  const std::string msh = text_of(model);
  CHECK(msh.find("$MeshFormat\n4.1") != std::string::npos);
  CHECK(msh.find("\"bladder\"") != std::string::npos);
  CHECK(msh.find("\"rectum\"") != std::string::npos);
  const std::string q = text_of(quality);
  CHECK(q.find("\"sicn\"") != std::string::npos);
  CHECK(q.find("\"mean_worst10\"") != std::string::npos);
  CHECK(q.find("\"inverted\": 0") != std::string::npos);

  // Existing output without --force is refused; with --force it is replaced; 2.2 on request.
  CHECK(run_cli("tetra " + a + " -o " + model.string()).exit_code == 1);
  REQUIRE(run_cli("tetra " + a + " -o " + model.string() + " --force --msh-version 2.2").exit_code == 0);
  CHECK(text_of(model).find("$MeshFormat\n2.2") != std::string::npos);

  REQUIRE(run_cli("tetra " + a + " " + b + " -o " + (dir / "m.vtk").string()).exit_code == 0);
  CHECK(text_of(dir / "m.vtk").find("DATASET UNSTRUCTURED_GRID") != std::string::npos);
  REQUIRE(run_cli("tetra " + a + " " + b + " --algorithm hxt -o " + (dir / "m.inp").string()).exit_code == 0);
  const std::string inp = text_of(dir / "m.inp");
  CHECK(inp.find("*ELEMENT, TYPE=C3D4, ELSET=bladder") != std::string::npos);
  CHECK(inp.find("*ELEMENT, TYPE=C3D4, ELSET=rectum") != std::string::npos);

  // Overlapping organs: one line on stderr, exit 1, nothing written.
  const std::string c = sphere_file(dir, "overlap.stl", 5.0, 6.0);
  const auto overlap = run_cli("tetra " + a + " " + c + " -o " + (dir / "bad.msh").string());
  CHECK(overlap.exit_code == 1);
  CHECK(overlap.err.find("intersect") != std::string::npos);
  CHECK(std::count(overlap.err.begin(), overlap.err.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(dir / "bad.msh"));

  CHECK(run_cli("tetra " + a + " --algorithm frontal -o " + (dir / "x.msh").string()).exit_code == 2);
  CHECK(run_cli("tetra " + a).exit_code == 2);
  CHECK(run_cli("tetra " + a + " --passes -1 -o " + (dir / "x.msh").string()).exit_code == 2);
  CHECK(run_cli("tetra " + a + " --optimize-threshold 0.5 --passes 2 -o " + (dir / "y.msh").string()).exit_code == 0);
  CHECK(run_cli("tetra " + a + " -o " + (dir / "x.txt").string()).exit_code == 2);  // not a model format
  fs::remove_all(dir);
}

TEST_CASE("pelvimesh tetra: --no-surface-prep / --no-improve switch the two stages off; --surface-prep") {
  const fs::path dir = temp_dir();
  const std::string a = sphere_file(dir, "organ.stl", 5.0, 0.0);
  const fs::path on = dir / "on.json", off = dir / "off.json";
  REQUIRE(run_cli("tetra " + a + " -o " + (dir / "on.msh").string() + " --quality " + on.string()).exit_code == 0);
  const auto r = run_cli("tetra " + a + " --no-surface-prep --no-improve -o " + (dir / "off.msh").string() +
                         " --quality " + off.string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string q_on = text_of(on), q_off = text_of(off);
  CHECK(q_on.find("\"tet_improve\"") != std::string::npos);
  CHECK(q_on.find("\"surface_prep\": []") == std::string::npos);
  CHECK(q_off.find("\"surface_prep\": []") != std::string::npos);
  CHECK(q_off.find("\"rounds\": 0") != std::string::npos);

  CHECK(q_on.find("\"method\": \"remesh\"") != std::string::npos);
  CHECK(q_on.find("\"hausdorff_mm\"") != std::string::npos);
  CHECK(q_on.find("\"vertices_after\"") != std::string::npos);

  // The earlier preparation on request; bad values refused.
  const fs::path relax = dir / "relax.json";
  REQUIRE(run_cli("tetra " + a + " --surface-prep relax -o " + (dir / "relax.msh").string() + " --quality " +
                  relax.string()).exit_code == 0);
  CHECK(text_of(relax).find("\"method\": \"relax\"") != std::string::npos);
  CHECK(run_cli("tetra " + a + " --gmsh-optimize -o " + (dir / "gmsh_opt.msh").string()).exit_code == 0);
  CHECK(run_cli("tetra " + a + " --surface-prep smooth -o " + (dir / "x.msh").string()).exit_code != 0);
  CHECK(run_cli("tetra " + a + " --shape-tolerance 0 -o " + (dir / "x.msh").string()).exit_code != 0);
  CHECK(run_cli("tetra " + a + " --remesh-length -1 -o " + (dir / "x.msh").string()).exit_code != 0);
  CHECK_FALSE(fs::exists(dir / "x.msh"));

  // Deterministic: the same input gives the same bytes.
  REQUIRE(run_cli("tetra " + a + " -o " + (dir / "one.vtk").string()).exit_code == 0);
  REQUIRE(run_cli("tetra " + a + " -o " + (dir / "two.vtk").string()).exit_code == 0);
  CHECK(text_of(dir / "one.vtk") == text_of(dir / "two.vtk"));
  fs::remove_all(dir);
}

TEST_CASE("pelvimesh fit --tetra: one model with a named volume per organ; refused before fitting") {
  const fs::path dir = temp_dir();
  REQUIRE(run_cli("phantom -n 1 --seed 3 -o " + (dir / "ph").string()).exit_code == 0);
  const std::string mask = (dir / "ph" / "P000" / "labels.nii.gz").string();
  const fs::path model = dir / "model.msh", quality = dir / "q.json";
  const std::string fit = "fit " + mask + " --labels bladder=1,rectum=3 --iterations 150 --template-level 3 --out-dir " +
                          (dir / "surf").string() + " --tetra " + model.string();
  const auto r = run_cli(fit + " --tetra-quality " + quality.string());
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  const std::string msh = text_of(model);
  CHECK(msh.find("\"bladder\"") != std::string::npos);
  CHECK(msh.find("\"rectum\"") != std::string::npos);
  const std::string q = text_of(quality);
  CHECK(q.find("\"inverted\": 0") != std::string::npos);
  CHECK(q.find("\"tet_improve\"") != std::string::npos);

  // The model exists: refused before any fitting (the surfaces are not rewritten).
  const auto stamp = fs::last_write_time(dir / "surf" / "bladder.stl");
  const auto refused = run_cli("fit " + mask + " --label 1 --iterations 5 -o " + (dir / "one.stl").string() +
                               " --tetra " + model.string());
  CHECK(refused.exit_code == 1);
  CHECK(refused.err.find("model.msh") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "one.stl"));
  CHECK(fs::last_write_time(dir / "surf" / "bladder.stl") == stamp);
  CHECK(run_cli("fit " + mask + " --label 1 -o " + (dir / "two.stl").string() + " --tetra-quality " +
                (dir / "x.json").string()).exit_code == 2);
  CHECK(run_cli("fit " + mask + " --label 1 -o " + (dir / "two.stl").string() + " --tetra " +
                (dir / "x.txt").string()).exit_code == 2);
  fs::remove_all(dir);
}
