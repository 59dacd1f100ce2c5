#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"
#include "common/file_io.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/mesh_checks.h"
#include "geometry/self_intersection.h"
#include "tests/support/shared_data.h"

using namespace pm;
using namespace pm::geo;

namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("pelvimesh_test_mesh_io_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

// An octahedron split once (18 vertices, 32 faces, closed, outward), with coordinates jittered
// to full double mantissas so that round trips are tested bit for bit.
Mesh jittered_sphere(std::uint64_t seed) {
  MatX3d V(6, 3);
  V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  std::vector<std::array<int, 3>> faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                           {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  std::vector<Eigen::RowVector3d> verts;
  for (int i = 0; i < 6; ++i) verts.push_back(V.row(i));
  std::map<std::pair<int, int>, int> mid;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    verts.push_back((0.5 * (verts[a] + verts[b])).normalized());
    return mid[key] = static_cast<int>(verts.size()) - 1;
  };
  std::vector<std::array<int, 3>> fine;
  for (auto [a, b, c] : faces) {
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    fine.push_back({a, ab, ca});
    fine.push_back({ab, b, bc});
    fine.push_back({ca, bc, c});
    fine.push_back({ab, bc, ca});
  }
  Rng rng(seed);
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i)
    m.V.row(static_cast<Eigen::Index>(i)) = 12.5 * verts[i] * (1.0 + 0.01 * rng.uniform(-1, 1));
  m.F.resize(static_cast<Eigen::Index>(fine.size()), 3);
  for (std::size_t f = 0; f < fine.size(); ++f)
    for (int c = 0; c < 3; ++c) m.F(static_cast<Eigen::Index>(f), c) = fine[f][c];
  return m;
}

// Every undirected edge used by exactly two faces.
bool is_closed(const MatX3i& F) {
  std::vector<std::pair<int, int>> edges;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) edges.push_back(std::minmax(F(f, k), F(f, (k + 1) % 3)));
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return true;
}

// Same faces with the same corner positions (vertex numbering may differ), within `rel`.
void check_same_geometry(const Mesh& a, const Mesh& b, double rel) {
  REQUIRE(a.F.rows() == b.F.rows());
  REQUIRE(a.V.rows() == b.V.rows());
  double worst = 0.0;
  for (Eigen::Index f = 0; f < a.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Eigen::RowVector3d pa = a.V.row(a.F(f, c)), pb = b.V.row(b.F(f, c));
      worst = std::max(worst, (pa - pb).norm() / std::max(1.0, pa.norm()));
    }
  CHECK(worst <= rel);
}

Bytes text_bytes(const std::string& s) { return Bytes(s.begin(), s.end()); }

// Start of the last line (the file ends with '\n').
std::size_t last_line_start(const Bytes& b) {
  std::size_t i = b.size() - 1;
  while (i > 0 && b[i - 1] != '\n') --i;
  return i;
}

}  // namespace

TEST_CASE("mesh round trips through every format and encoding") {
  const Mesh mesh = jittered_sphere(7);
  struct Case {
    std::string name;
    MeshEncoding encoding;
    bool exact;
  };
  const std::vector<Case> cases = {
      {"a.obj", MeshEncoding::format_default, true},  {"b.off", MeshEncoding::format_default, true},
      {"c.ply", MeshEncoding::format_default, true},  {"d.ply", MeshEncoding::ascii, true},
      {"e.vtk", MeshEncoding::format_default, true},  {"f.vtk", MeshEncoding::binary, true},
      {"g.stl", MeshEncoding::format_default, false}, {"h.stl", MeshEncoding::ascii, false},
      {"I.STL", MeshEncoding::binary, false},         {"J.Obj", MeshEncoding::ascii, true}};
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::string path = temp_path(c.name);
    write_mesh(path, mesh, {c.encoding});
    const Mesh back = read_mesh(path);
    if (c.exact) {
      CHECK(back.V == mesh.V);
      CHECK(back.F == mesh.F);
    } else {
      // Float storage; welding keeps first-occurrence order, which here is not the index order.
      check_same_geometry(mesh, back, 1e-6);
    }
    CHECK(is_closed(back.F));
  }
  // Default encodings: STL and PLY binary, VTK ASCII.
  CHECK(read_file(temp_path("g.stl")).size() == 84 + 50 * static_cast<std::size_t>(mesh.F.rows()));
  const Bytes ply = read_file(temp_path("c.ply"));
  CHECK(std::string(ply.begin(), ply.begin() + 40).find("binary_little_endian") != std::string::npos);
  const Bytes vtk = read_file(temp_path("e.vtk"));
  CHECK(std::string(vtk.begin(), vtk.begin() + 60).find("ASCII") != std::string::npos);
  CHECK_THROWS_AS(write_mesh(temp_path("x.obj"), mesh, {MeshEncoding::binary}), InputError);
}

TEST_CASE("the real STL meshes read welded and closed" * pm::test::needs_shared_data()) {
  const std::string dir = pm::test::shared_data("real/meshes/");
  const std::vector<std::pair<std::string, int>> files = {
      {"hra_male_bladder.stl", 2332}, {"hra_female_uterus.stl", 7502}, {"hra_male_rectum.stl", 572}};
  for (const auto& [name, vertices] : files) {
    CAPTURE(name);
    const Mesh m = read_mesh(dir + name);
    CHECK(m.V.rows() == vertices);
    CHECK(m.F.rows() == 2 * vertices - 4);  // closed genus 0: F = 2V - 4
    CHECK(is_closed(m.F));
    // Welding is first-occurrence order: vertex v first appears after vertices 0..v-1.
    int next = 0;
    bool ordered = true;
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) {
        if (m.F(f, c) > next) ordered = false;
        if (m.F(f, c) == next) ++next;
      }
    CHECK(ordered);
  }
}

TEST_CASE("a binary STL whose header begins with 'solid' is read as binary") {
  const Mesh mesh = jittered_sphere(3);
  Bytes bin = write_stl(mesh, MeshEncoding::binary);
  const std::string fake = "solid looks like ascii";
  std::copy(fake.begin(), fake.end(), bin.begin());
  const Mesh back = read_stl(bin, "fake.stl");
  check_same_geometry(mesh, back, 1e-6);
  // ASCII and binary readers agree to float precision.
  check_same_geometry(read_stl(write_stl(mesh, MeshEncoding::ascii), "a.stl"), back, 1e-7);
}

TEST_CASE("truncated files throw FileError at every cut point") {
  const Mesh mesh = jittered_sphere(11);
  auto check_cuts = [](const Bytes& full, std::size_t end, Mesh (*reader)(const Bytes&, const std::string&)) {
    int failures = 0;
    for (std::size_t cut = 0; cut < end; ++cut) {
      const Bytes part(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
      try {
        reader(part, "cut");
      } catch (const FileError&) {
        ++failures;
      }
    }
    CHECK(failures == static_cast<int>(end));
  };
  // Binary formats: any cut (the binary VTK writer ends with one optional newline).
  check_cuts(write_stl(mesh, MeshEncoding::binary), write_stl(mesh, MeshEncoding::binary).size(), read_stl);
  check_cuts(write_ply(mesh, MeshEncoding::binary), write_ply(mesh, MeshEncoding::binary).size(), read_ply);
  check_cuts(write_vtk(mesh, MeshEncoding::binary), write_vtk(mesh, MeshEncoding::binary).size() - 1, read_vtk);
  // Counted text formats: a cut inside the last line may still leave valid numbers, so cut
  // anywhere before it.
  for (auto [bytes, reader] : {std::pair{write_off(mesh), &read_off}, std::pair{write_ply(mesh, MeshEncoding::ascii), &read_ply},
                               std::pair{write_vtk(mesh, MeshEncoding::ascii), &read_vtk},
                               std::pair{write_stl(mesh, MeshEncoding::ascii), &read_stl}})
    check_cuts(bytes, last_line_start(bytes), reader);
}

TEST_CASE("garbage and bad content throw FileError") {
  Rng rng(5);
  Bytes noise(1001);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng.below(256));
  for (auto reader : {&read_stl, &read_obj, &read_ply, &read_off, &read_vtk}) CHECK_THROWS_AS(reader(noise, "noise"), FileError);
  for (auto reader : {&read_stl, &read_obj, &read_ply, &read_off, &read_vtk}) CHECK_THROWS_AS(reader(Bytes{}, "empty"), FileError);

  const char* tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  CHECK_THROWS_WITH_AS(read_obj(text_bytes(std::string(tri) + "f 1 2 4\n"), "x.obj"), "x.obj: face index out of range", FileError);
  CHECK_THROWS_AS(read_obj(text_bytes(std::string(tri) + "f 0 1 2\n"), "x.obj"), FileError);
  CHECK_THROWS_AS(read_obj(text_bytes(std::string(tri) + "f 1 2\n"), "x.obj"), FileError);
  CHECK_THROWS_AS(read_obj(text_bytes("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "x.obj"), FileError);
  CHECK_THROWS_AS(read_obj(text_bytes(tri), "x.obj"), FileError);  // no faces
  CHECK_THROWS_AS(read_obj(text_bytes("v 0 0 0x1\n"), "x.obj"), FileError);
  CHECK_THROWS_AS(read_off(text_bytes("OFF\n0 0 0\n"), "x.off"), FileError);
  CHECK_THROWS_AS(read_off(text_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"), "x.off"), FileError);
  CHECK_THROWS_AS(read_off(text_bytes("OFF\n99999999 1 0\n0 0 0\n"), "x.off"), FileError);
  CHECK_THROWS_AS(read_ply(text_bytes("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                      "0 0 0\n1 0 0\n0 1 inf\n3 0 1 2\n"),
                           "x.ply"),
                  FileError);
  CHECK_THROWS_AS(read_ply(text_bytes("ply\nformat ascii 1.0\nelement vertex 1000000\nproperty float x\nend_header\n"), "x.ply"), FileError);
  CHECK_THROWS_AS(read_vtk(text_bytes("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                                      "POLYGONS 1 5\n3 0 1 2\n"),
                           "x.vtk"),
                  FileError);
  CHECK_THROWS_AS(read_vtk(text_bytes("# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n"), "x.vtk"), FileError);

  const std::string unknown = temp_path("mesh.xyz");
  CHECK_THROWS_WITH_AS(read_mesh(unknown), doctest::Contains("mesh.xyz"), InputError);
  CHECK_THROWS_AS(write_mesh(unknown, jittered_sphere(1)), InputError);
  CHECK_THROWS_AS(read_mesh(temp_path("does_not_exist.stl")), FileError);
  Mesh bad = jittered_sphere(1);
  bad.F(0, 0) = 1000;
  CHECK_THROWS_AS(write_mesh(temp_path("bad.ply"), bad), InputError);
}

TEST_CASE("OBJ face forms, negative indices and polygons") {
  const std::string obj =
      "# comment\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvn 0 0 1\n"
      "g group\nusemtl m\ns 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\nf 1/1 3/1 2/1\nl 1 2\n";
  const Mesh m = read_obj(text_bytes(obj), "x.obj");
  MatX3i expected(4, 3);
  expected << 0, 1, 2, 0, 2, 3, 0, 2, 3, 0, 2, 1;
  CHECK(m.V.rows() == 4);
  CHECK(m.F == expected);
  CHECK(m.V(2, 0) == 1.0);
}

TEST_CASE("OFF with comments, counts on the keyword line, no keyword, polygons") {
  const Mesh a = read_off(text_bytes("# head\nOFF 4 1 0 # counts\n\n0 0 0\n1 0 0 # c\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n"), "a.off");
  MatX3i fan(2, 3);
  fan << 0, 1, 2, 0, 2, 3;
  CHECK(a.F == fan);
  const Mesh b = read_off(text_bytes("4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"), "b.off");
  CHECK(b.F == fan);
  CHECK(b.V == a.V);
}

TEST_CASE("PLY big endian with extra properties, elements and count/index types") {
  using io_detail::append_binary;
  using io_detail::append_text;
  Bytes b;
  append_text(b,
              "ply\nformat binary_big_endian 1.0\ncomment made by hand\nelement camera 1\nproperty short a\n"
              "property list int double b\nelement vertex 4\nproperty uchar red\nproperty double x\nproperty float y\n"
              "property float z\nproperty list ushort short junk\nelement face 2\nproperty int flags\n"
              "property list int uint vertex_indices\nproperty float w\nend_header\n");
  append_binary(b, std::int16_t{7}, true);
  append_binary(b, std::int32_t{2}, true);
  append_binary(b, 1.5, true);
  append_binary(b, 2.5, true);
  const double xs[4] = {0.1, 1.0, 1.0, 0.0};
  for (int v = 0; v < 4; ++v) {
    b.push_back(200);
    append_binary(b, xs[v], true);
    append_binary(b, static_cast<float>(v), true);
    append_binary(b, -0.5f, true);
    append_binary(b, std::uint16_t{1}, true);
    append_binary(b, std::int16_t{-3}, true);
  }
  append_binary(b, std::int32_t{9}, true);
  append_binary(b, std::int32_t{4}, true);
  for (std::uint32_t i : {0u, 1u, 2u, 3u}) append_binary(b, i, true);
  append_binary(b, 1.0f, true);
  append_binary(b, std::int32_t{9}, true);
  append_binary(b, std::int32_t{3}, true);
  for (std::uint32_t i : {3u, 2u, 1u}) append_binary(b, i, true);
  append_binary(b, 1.0f, true);
  const Mesh m = read_ply(b, "be.ply");
  MatX3i expected(3, 3);
  expected << 0, 1, 2, 0, 2, 3, 3, 2, 1;
  CHECK(m.F == expected);
  CHECK(m.V(0, 0) == 0.1);
  CHECK(m.V(3, 1) == 3.0);
  CHECK(m.V(2, 2) == -0.5);
  // One byte short of the end is truncated.
  CHECK_THROWS_AS(read_ply(Bytes(b.begin(), b.end() - 1), "be.ply"), FileError);
}

TEST_CASE("VTK 5.1 OFFSETS/CONNECTIVITY polygons, METADATA and trailing data") {
  const std::string vtk =
      "# vtk DataFile Version 5.1\nvtk output\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n0 0 0 1 0 0 1 1 0\n0 1 0\n"
      "METADATA\nINFORMATION 0\n\nPOLYGONS 3 7\nOFFSETS vtktypeint64\n0 4 7\nCONNECTIVITY vtktypeint64\n0 1 2 3 3 2 1\n"
      "CELL_DATA 2\nSCALARS s float\nLOOKUP_TABLE default\n1 2\n";
  const Mesh m = read_vtk(text_bytes(vtk), "x.vtk");
  MatX3i expected(3, 3);
  expected << 0, 1, 2, 0, 2, 3, 3, 2, 1;
  CHECK(m.F == expected);
  CHECK(m.V(2, 1) == 1.0);
}

TEST_CASE("randomly corrupted files either read or throw FileError") {
  const Mesh mesh = jittered_sphere(13);
  using Reader = Mesh (*)(const Bytes&, const std::string&);
  const std::vector<std::pair<Bytes, Reader>> files = {
      {write_stl(mesh, MeshEncoding::binary), &read_stl}, {write_stl(mesh, MeshEncoding::ascii), &read_stl},
      {write_obj(mesh), &read_obj},
      {write_ply(mesh, MeshEncoding::binary), &read_ply}, {write_ply(mesh, MeshEncoding::ascii), &read_ply},
      {write_off(mesh), &read_off},
      {write_vtk(mesh, MeshEncoding::binary), &read_vtk}, {write_vtk(mesh, MeshEncoding::ascii), &read_vtk}};
  Rng rng(17);
  int thrown = 0, read = 0;
  for (const auto& [bytes, reader] : files) {
    for (int trial = 0; trial < 300; ++trial) {
      Bytes b = bytes;
      // Corrupt a few bytes, biased towards the header where counts and types live.
      const int flips = 1 + static_cast<int>(rng.below(4));
      for (int k = 0; k < flips; ++k) {
        const std::size_t limit = rng.below(2) ? std::min<std::size_t>(b.size(), 300) : b.size();
        b[rng.below(limit)] = static_cast<std::uint8_t>(rng.below(256));
      }
      try {
        const Mesh m = reader(b, "fuzz");
        CHECK(m.V.allFinite());
        CHECK(m.F.minCoeff() >= 0);
        CHECK(m.F.maxCoeff() < m.V.rows());
        ++read;
      } catch (const FileError&) {
        ++thrown;
      }
    }
  }
  CHECK(thrown > 100);
  CHECK(read > 100);
}

TEST_CASE("coordinates: an STL cannot store one beyond the float range; check_coordinates_mm names the file") {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  CHECK_NOTHROW(write_stl(m, MeshEncoding::binary));
  check_coordinates_mm(m, "t.stl");
  m.V(3, 2) = 1e39;  // finite as a double, infinity as a float
  CHECK_THROWS_AS(write_stl(m, MeshEncoding::binary), InputError);
  CHECK_NOTHROW(write_obj(m));  // doubles: stored as given
  try {
    check_coordinates_mm(m, "t.stl");
    FAIL("1e39 mm is beyond 1e6 mm");
  } catch (const FileError& e) {
    CHECK(std::string(e.what()).rfind("t.stl: coordinates up to 1e+39 mm", 0) == 0);
  }
  m.V(3, 2) = 2e6;
  CHECK_NOTHROW(check_coordinates_mm(m, "t.stl", 3e6));
  CHECK_THROWS_AS(check_coordinates_mm(m, "t.stl"), FileError);
}

TEST_CASE("write_mesh: an STL whose float rounding would fold the surface is refused; doubles are kept") {
  // A sphere of radius 3 mm with edges of ~0.37 mm (level 3). Near the origin the floats of STL
  // move a vertex by ~1e-7 mm; 1e7 mm away they keep whole mm (a float's step is 1 there), which
  // folds it.
  Mesh sphere = icosphere(3);
  sphere.V *= 3.0;
  REQUIRE(check_mesh(sphere).fe_ready());
  const std::string near = temp_path("near.stl");
  write_mesh(near, sphere);
  CHECK(check_mesh(read_mesh(near)).fe_ready());

  Mesh far = sphere;
  far.V.array() += 1e7;
  REQUIRE(check_mesh(far).fe_ready());  // in doubles the shift changes nothing
  Mesh rounded = far;
  rounded.V = far.V.cast<float>().cast<double>();
  REQUIRE_FALSE(check_mesh(rounded).fe_ready());  // the case this test is about
  const std::string far_stl = temp_path("far.stl");
  try {
    write_mesh(far_stl, far);
    FAIL("rounding to floats folds the far sphere");
  } catch (const InputError& e) {
    const std::string what = e.what();
    CHECK(what.rfind(far_stl + ": rounded to the 32-bit floats of STL", 0) == 0);
    CHECK(what.find("write .obj, .ply or .vtk") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(far_stl));
  const std::string far_obj = temp_path("far.obj");
  write_mesh(far_obj, far);
  CHECK(check_mesh(read_mesh(far_obj)).fe_ready());

  // A surface that already crosses itself is written as it is: rounding adds nothing.
  Mesh folded = sphere;
  folded.V.row(0) *= -1.5;  // through the far side
  const std::size_t crossing = self_intersections(folded).size();
  REQUIRE(crossing > 0);
  const std::string folded_stl = temp_path("folded.stl");
  write_mesh(folded_stl, folded);
  CHECK(self_intersections(read_mesh(folded_stl)).size() == crossing);
}
