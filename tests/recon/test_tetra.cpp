#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/error.h"
#include "common/parallel.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_measures.h"
#include "recon/tetra/gmsh_session.h"
#include "recon/tetra/tet_io.h"
#include "recon/tetra/tet_mesh.h"
#include "recon/tetra/tet_quality.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::tetra;

namespace {

geo::Mesh sphere(int level, double radius, const Eigen::Vector3d& centre) {
  geo::Mesh m = geo::icosphere(level);
  m.V *= radius;
  m.V.rowwise() += centre.transpose();
  return m;
}

const Eigen::Vector3d kRegular[4] = {{0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0},
                                     {0.5, std::sqrt(3.0) / 6, std::sqrt(2.0 / 3.0)}};

double tet_volume_sum(const TetMesh& m) {
  double v = 0;
  for (Eigen::Index t = 0; t < m.T.rows(); ++t) {
    Eigen::Matrix3d J;
    for (int k = 0; k < 3; ++k) J.col(k) = (m.V.row(m.T(t, k + 1)) - m.V.row(m.T(t, 0))).transpose();
    v += J.determinant() / 6;
  }
  return v;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("tet quality: regular tet is 1, scaled/rotated/translated too; inverted negative; sliver near 0") {
  const TetQuality q = tet_quality(kRegular[0], kRegular[1], kRegular[2], kRegular[3]);
  CHECK(q.sicn == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(q.sige == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(q.gamma == doctest::Approx(1.0).epsilon(1e-12));

  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Vector3d p[4];
  for (int k = 0; k < 4; ++k) p[k] = 3.7 * R * kRegular[k] + Eigen::Vector3d(10, -4, 2);
  const TetQuality moved = tet_quality(p[0], p[1], p[2], p[3]);
  CHECK(std::abs(moved.sicn - 1.0) < 1e-12);
  CHECK(std::abs(moved.sige - 1.0) < 1e-12);
  CHECK(std::abs(moved.gamma - 1.0) < 1e-12);
  // Any vertex first: the measures do not depend on which vertex is p1 (even permutation).
  const TetQuality cyc = tet_quality(p[1], p[2], p[0], p[3]);
  CHECK(std::abs(cyc.sicn - 1.0) < 1e-12);

  const TetQuality inverted = tet_quality(kRegular[0], kRegular[2], kRegular[1], kRegular[3]);
  CHECK(inverted.sicn == doctest::Approx(-1.0).epsilon(1e-12));
  CHECK(inverted.sige < 0.0);

  // Sliver: four nearly coplanar points forming a square.
  const TetQuality sliver = tet_quality({0, 0, 0}, {1, 0, 0}, {1, 1, 1e-4}, {0, 1, 0});
  CHECK(std::abs(sliver.sicn) < 1e-3);
  CHECK(std::abs(sliver.sige) < 1e-3);
  CHECK(std::abs(sliver.gamma) < 1e-3);
  // Flat tet: all zero.
  const TetQuality flat = tet_quality({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0});
  CHECK(flat.sicn == 0.0);
  CHECK(flat.gamma == 0.0);

  // A moderately distorted tet lies strictly between 0 and 1.
  const TetQuality mid = tet_quality({0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 0.5});
  CHECK(mid.sicn > 0.0);
  CHECK(mid.sicn < 1.0);
  CHECK(mid.gamma > 0.0);
  CHECK(mid.gamma < 1.0);
}

TEST_CASE("tet_sicn equals tet_quality's SICN (random, flat and inverted tets)") {
  Rng rng(5);
  for (int k = 0; k < 200; ++k) {
    Eigen::Vector3d p[4];
    for (auto& x : p) x = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    if (k % 50 == 0) p[3] = p[0] + 0.5 * (p[1] - p[0]);  // flat: 0
    CHECK(tet_sicn(p[0], p[1], p[2], p[3]) == tet_quality(p[0], p[1], p[2], p[3]).sicn);
  }
}

TEST_CASE("quality stats: min, mean of the 10 worst, histogram") {
  std::vector<double> v;
  for (int i = 0; i < 20; ++i) v.push_back(1.0 - 0.05 * i);  // 1.0 .. 0.05
  const QualityStats s = quality_stats(v);
  CHECK(s.min == doctest::Approx(0.05));
  CHECK(s.argmin == 19);
  double worst = 0;
  for (int i = 10; i < 20; ++i) worst += v[i];
  CHECK(s.mean_worst10 == doctest::Approx(worst / 10));
  int total = 0;
  for (int c : s.histogram) total += c;
  CHECK(total == 20);
  CHECK(s.histogram[0] + s.histogram[1] + s.histogram[2] + s.histogram[3] + s.histogram[4] == 0);
}

TEST_CASE("tetrahedralize: sphere fills its volume, no inverted tets, matches Gmsh's own SICN/SIGE/gamma") {
  const geo::Mesh s = sphere(3, 10.0, {1, 2, 3});
  TetraOptions as_given;  // the surface is kept exactly (tet improvement never moves it)
  as_given.prepare_surfaces = false;
  const TetMesh m = tetrahedralize({s}, as_given);
  REQUIRE(m.T.rows() > 100);
  CHECK(m.region.size() == static_cast<std::size_t>(m.T.rows()));
  CHECK(m.region_names == std::vector<std::string>{"organ_1"});
  const QualityReport r = quality_report(m);
  CHECK(r.inverted == 0);
  CHECK(r.sicn.min > 0.0);
  // Volume of the polyhedron: signed surface volume.
  double surface_volume = 0;
  for (Eigen::Index f = 0; f < s.F.rows(); ++f)
    surface_volume += s.V.row(s.F(f, 0)).dot(s.V.row(s.F(f, 1)).cross(s.V.row(s.F(f, 2)))) / 6;
  CHECK(tet_volume_sum(m) == doctest::Approx(surface_volume).epsilon(1e-9));

  const std::vector<TetQuality> ours = tet_qualities(m);
  const std::vector<double> sicn = gmsh_reference_quality(m, "SICN");
  const std::vector<double> sige = gmsh_reference_quality(m, "SIGE");
  const std::vector<double> gamma = gmsh_reference_quality(m, "Gamma");
  double d_sicn = 0, d_sige = 0, d_gamma = 0;
  for (std::size_t t = 0; t < ours.size(); ++t) {
    d_sicn = std::max(d_sicn, std::abs(ours[t].sicn - sicn[t]));
    d_sige = std::max(d_sige, std::abs(ours[t].sige - sige[t]));
    d_gamma = std::max(d_gamma, std::abs(ours[t].gamma - gamma[t]));
  }
  MESSAGE("max |ours - gmsh|: SICN " << d_sicn << " SIGE " << d_sige << " gamma " << d_gamma);
  CHECK(d_sicn < 1e-4);
  CHECK(d_sige < 1e-4);
  CHECK(d_gamma < 1e-4);
}

TEST_CASE("tetrahedralize: element size and HXT") {
  const geo::Mesh s = sphere(2, 10.0, {0, 0, 0});
  const TetMesh coarse = tetrahedralize({s});
  TetraOptions fine_options;
  fine_options.element_size = 1.5;
  const TetMesh fine = tetrahedralize({s}, fine_options);
  CHECK(fine.T.rows() > 2 * coarse.T.rows());
  TetraOptions hxt;
  hxt.algorithm = TetAlgorithm::hxt;
  const TetMesh h = tetrahedralize({s}, hxt);
  CHECK(h.T.rows() > 0);
  CHECK(quality_report(h).inverted == 0);
  CHECK(tet_volume_sum(h) == doctest::Approx(tet_volume_sum(coarse)).epsilon(1e-9));
}

TEST_CASE("tetrahedralize: the Delaunay iteration cap reaches Gmsh (fewer interior nodes), a negative cap is refused") {
  const geo::Mesh s = sphere(3, 10.0, {0, 0, 0});
  TetraOptions as_given;  // no surface remeshing, no tet improvement: the nodes are Gmsh's
  as_given.prepare_surfaces = false;
  as_given.improve = false;
  const TetMesh free_run = tetrahedralize({s}, as_given);
  TetraOptions capped = as_given;
  capped.max_delaunay_iterations = 1;
  const TetMesh stopped = tetrahedralize({s}, capped);
  MESSAGE("nodes: no cap " << free_run.V.rows() << ", cap 1 " << stopped.V.rows() << " (surface " << s.V.rows() << ")");
  REQUIRE(free_run.V.rows() > s.V.rows() + 10);  // the refinement inserts interior points...
  CHECK(stopped.V.rows() < free_run.V.rows());   // ...and the cap stops it early
  CHECK(stopped.V.rows() >= s.V.rows());
  CHECK(quality_report(stopped).inverted == 0);
  CHECK(tet_volume_sum(stopped) == doctest::Approx(tet_volume_sum(free_run)).epsilon(1e-9));
  TetraOptions negative = as_given;
  negative.max_delaunay_iterations = -1;
  CHECK(error_of([&] { tetrahedralize({s}, negative); }).find("Delaunay iteration cap") != std::string::npos);
}

TEST_CASE("tetrahedralize: a self-intersecting surface is refused before Gmsh with the triangle ids") {
  geo::Mesh s = sphere(2, 10.0, {0, 0, 0});
  s.V.row(0) *= -1.5;  // pushed through the sphere and out of the other side
  const std::string msg = error_of([&] { tetrahedralize({s}); });  // surface preparation does not hide it
  INFO(msg);
  CHECK(msg.find("self-intersecting") != std::string::npos);
  CHECK(msg.find(" x ") != std::string::npos);
  CHECK(msg.find("gmsh") == std::string::npos);

  geo::Mesh open = sphere(1, 1.0, {0, 0, 0});
  open.F.conservativeResize(open.F.rows() - 1, 3);
  CHECK(error_of([&] { tetrahedralize({open}); }).find("not closed") != std::string::npos);
  geo::Mesh inward = sphere(1, 1.0, {0, 0, 0});
  inward.F.col(1).swap(inward.F.col(2));
  CHECK(error_of([&] { tetrahedralize({inward}); }).find("inward") != std::string::npos);
  CHECK(error_of([&] { tetrahedralize({}); }).find("no surface") != std::string::npos);
}

TEST_CASE("tetrahedralize: multi-organ model, one region per surface; overlapping surfaces refused") {
  const geo::Mesh a = sphere(2, 5.0, {0, 0, 0}), b = sphere(2, 4.0, {12, 0, 0});
  TetraOptions options;
  options.names = {"bladder", "rectum"};
  const TetMesh m = tetrahedralize({a, b}, options);
  CHECK(m.region_names == options.names);
  int in_a = 0, in_b = 0;
  for (Eigen::Index t = 0; t < m.T.rows(); ++t) {
    const Eigen::Vector3d c = (m.V.row(m.T(t, 0)) + m.V.row(m.T(t, 1)) + m.V.row(m.T(t, 2)) + m.V.row(m.T(t, 3))) / 4;
    if (m.region[t] == 0) in_a += c.norm() < 5.0;
    else in_b += (c - Eigen::Vector3d(12, 0, 0)).norm() < 4.0;
  }
  const auto count0 = std::count(m.region.begin(), m.region.end(), 0);
  CHECK(in_a == count0);
  CHECK(in_b == m.T.rows() - count0);
  CHECK(count0 > 0);
  CHECK(count0 < m.T.rows());

  const geo::Mesh c = sphere(2, 5.0, {7, 0, 0});
  const std::string msg = error_of([&] { tetrahedralize({a, c}, options); });
  INFO(msg);
  CHECK(msg.find("bladder and rectum intersect") != std::string::npos);
}

TEST_CASE("tetrahedralize: organs meshed and improved one by one, side by side: each region is the organ's own mesh, whatever the thread count") {
  const geo::Mesh a = sphere(3, 5.0, {0, 0, 0}), b = sphere(2, 4.0, {12, 0, 0}), c = sphere(2, 3.0, {0, 11, 0});
  TetraOptions options;
  options.names = {"a", "b", "c"};
  TetraLog log2;
  TetMesh two;
  {
    ThreadLimit limit(2);
    two = tetrahedralize({a, b, c}, options, &log2);
  }
  TetMesh one;
  {
    ThreadLimit limit(1);
    one = tetrahedralize({a, b, c}, options);
  }
  CHECK(one.V == two.V);
  CHECK(one.T == two.T);
  CHECK(one.region == two.region);
  // Region r holds exactly what meshing surface r alone gives, shifted by the nodes before it.
  TetraOptions alone;
  Eigen::Index node0 = 0, tet0 = 0;
  int sicn_rounds = 0;
  for (int r = 0; r < 3; ++r) {
    TetraLog log;
    const TetMesh m = tetrahedralize({std::vector<geo::Mesh>{a, b, c}[static_cast<std::size_t>(r)]}, alone, &log);
    sicn_rounds = std::max(sicn_rounds, log.improve.rounds);
    REQUIRE(tet0 + m.T.rows() <= two.T.rows());
    CHECK(two.V.middleRows(node0, m.V.rows()) == m.V);
    CHECK(MatX4i(two.T.middleRows(tet0, m.T.rows()).array() - static_cast<int>(node0)) == m.T);
    CHECK(std::count(two.region.begin() + tet0, two.region.begin() + tet0 + m.T.rows(), r) == m.T.rows());
    node0 += m.V.rows(), tet0 += m.T.rows();
  }
  CHECK(node0 == two.V.rows());
  CHECK(tet0 == two.T.rows());
  CHECK(log2.improve.rounds == sicn_rounds);
  CHECK(log2.improve.sicn_min_after >= log2.improve.sicn_min_before);
}

TEST_CASE("merge_regions: nodes and tets concatenated, indices shifted, one region per part") {
  TetMesh p, q;
  p.V = geo::MatX3d::Random(4, 3);
  p.T.resize(1, 4);
  p.T << 0, 1, 2, 3;
  p.region = {5};
  q.V = geo::MatX3d::Random(5, 3);
  q.T.resize(2, 4);
  q.T << 0, 1, 2, 3, 1, 2, 3, 4;
  q.region = {0, 0};
  const TetMesh m = merge_regions({p, q});
  REQUIRE(m.V.rows() == 9);
  CHECK(m.V.topRows(4) == p.V);
  CHECK(m.V.bottomRows(5) == q.V);
  REQUIRE(m.T.rows() == 3);
  CHECK(m.T.row(0) == p.T.row(0));
  CHECK(m.T(1, 0) == 4);
  CHECK(m.T(2, 3) == 8);
  CHECK(m.region == std::vector<int>{0, 1, 1});
  CHECK(merge_regions({}).T.rows() == 0);
}

TEST_CASE("msh output 4.1 and 2.2, atomic") {
  TetraOptions named;
  named.names = {"bladder"};
  const TetMesh m = tetrahedralize({sphere(1, 3.0, {0, 0, 0})}, named);
  const auto dir = std::filesystem::temp_directory_path() / "pelvimesh_test_tetra_msh";
  std::filesystem::create_directories(dir);
  for (int version : {41, 22}) {
    const std::string path = (dir / "m").string() + std::to_string(version) + ".msh";
    gmsh_write_msh(m, path, version);
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    CHECK(s.find(version == 41 ? "4.1" : "2.2") != std::string::npos);
    CHECK(s.find("\"bladder\"") != std::string::npos);
  }
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 2);  // no temporary left behind
  CHECK_THROWS_AS(gmsh_write_msh(m, (dir / "x.msh").string(), 30), InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("real data: HRA male bladder tetrahedralises without inverted elements" * pm::test::needs_shared_data()) {
  const geo::Mesh bladder = geo::read_mesh(pm::test::shared_data("real/meshes/hra_male_bladder.stl"));
  const auto t0 = std::chrono::steady_clock::now();
  const TetMesh m = tetrahedralize({bladder});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const QualityReport r = quality_report(m);
  MESSAGE("bladder: V " << bladder.V.rows() << " F " << bladder.F.rows() << " -> " << r.num_nodes << " nodes "
                        << r.num_tets << " tets in " << seconds << " s; SICN min " << r.sicn.min << " worst10 "
                        << r.sicn.mean_worst10 << "; SIGE min " << r.sige.min << " worst10 " << r.sige.mean_worst10
                        << "; gamma min " << r.gamma.min << " worst10 " << r.gamma.mean_worst10 << "; inverted "
                        << r.inverted);
  CHECK(r.inverted == 0);
  CHECK(r.sicn.min > 0.0);
}

TEST_CASE("VTK and Abaqus outputs, quality JSON") {
  TetMesh m;
  m.V.resize(5, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  m.T.resize(2, 4);
  m.T << 0, 1, 2, 3, 1, 2, 3, 4;
  m.region = {0, 1};
  m.region_names = {"bladder", "rectum"};
  const std::string vtk = tet_mesh_vtk(m);
  CHECK(vtk.find("POINTS 5 double") != std::string::npos);
  CHECK(vtk.find("CELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\n") != std::string::npos);
  CHECK(vtk.find("CELL_TYPES 2\n10\n10\n") != std::string::npos);
  CHECK(vtk.find("LOOKUP_TABLE default\n0\n1\n") != std::string::npos);
  const std::string inp = tet_mesh_abaqus(m);
  CHECK(inp.find("*NODE\n1, 0, 0, 0\n") != std::string::npos);
  CHECK(inp.find("*ELEMENT, TYPE=C3D4, ELSET=bladder\n1, 1, 2, 3, 4\n") != std::string::npos);
  CHECK(inp.find("*ELEMENT, TYPE=C3D4, ELSET=rectum\n2, 2, 3, 4, 5\n") != std::string::npos);

  const auto dir = std::filesystem::temp_directory_path() / "pelvimesh_test_tetra_io";
  std::filesystem::create_directories(dir);
  write_tet_mesh((dir / "a.VTK").string(), m);
  CHECK(std::filesystem::exists(dir / "a.VTK"));
  CHECK_THROWS_AS(write_tet_mesh((dir / "a.stl").string(), m), InputError);
  TetMesh bad = m;
  bad.T(0, 0) = 7;
  CHECK_THROWS_AS(write_tet_mesh((dir / "b.inp").string(), bad), InputError);
  std::filesystem::remove_all(dir);

  const QualityReport r = quality_report(m);
  const std::string j = to_json(r).dump();
  CHECK(j.find("\"inverted\"") != std::string::npos);
  CHECK(j.find("\"mean_worst10\"") != std::string::npos);
}

TEST_CASE("gmsh session: Gmsh's own failure on a self-intersecting surface becomes an InputError with the reason") {
  geo::Mesh s = sphere(2, 10.0, {0, 0, 0});
  s.V.row(0) *= -1.5;
  const std::string msg = error_of([&] { gmsh_mesh_volumes({s}, GmshMeshOptions{}); });
  INFO(msg);
  CHECK(msg.rfind("gmsh: tetrahedralize: ", 0) == 0);
  CHECK(msg.size() > std::string("gmsh: tetrahedralize: ").size());
  // The session is usable again afterwards.
  CHECK(tetrahedralize({sphere(1, 2.0, {0, 0, 0})}).T.rows() > 0);
}
TEST_CASE("tetrahedralize: the work is bounded before Gmsh (estimated tets, coordinates)") {
  const geo::Mesh s = sphere(2, 10.0, Eigen::Vector3d::Zero());
  // A regular tet of edge h holds h^3 / (6 sqrt 2): 4189 mm^3 at h = 1 mm makes ~3.55e4 tets.
  const double estimate = estimated_tets(s, 1.0);
  CHECK(estimate == doctest::Approx(std::abs(geo::signed_volume(s)) * 6.0 * std::sqrt(2.0)));
  CHECK(estimate == doctest::Approx(estimated_tets(s, 2.0) * 8.0));
  TetraOptions o;
  o.element_size = 0.001;  // ~3.6e13 tets: would not end inside Gmsh
  try {
    tetrahedralize({s}, o);
    FAIL("no LimitError");
  } catch (const LimitError& e) {
    CHECK(e.limit() == "max-elements");
    CHECK(std::string(e.what()).find("tetrahedra") != std::string::npos);
  }
  o.element_size = 0;
  o.surface_prep.remesh.target_edge_length = 0.001;  // the remeshed surface is refused first
  CHECK(error_of([&] { tetrahedralize({s}, o); }).find("triangles") != std::string::npos);
  geo::Mesh far = s;
  far.V *= 1e35;
  CHECK(error_of([&] { tetrahedralize({far}, {}); }).find("coordinates up to") != std::string::npos);
  // Within the estimate's limit, the mesh is made.
  o = TetraOptions{};
  o.element_size = 2.0;
  o.max_elements = 2.0 * estimated_tets(s, 2.0);
  CHECK(tetrahedralize({s}, o).T.rows() > 0);
}
