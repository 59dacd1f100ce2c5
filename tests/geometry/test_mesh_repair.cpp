#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/icosphere.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "geometry/mesh_repair.h"
#include "tests/support/shared_data.h"

using namespace pm::geo;

namespace {

// Every face gets its own three vertices, as an STL file stores them.
Mesh to_soup(const Mesh& m) {
  Mesh s;
  s.V.resize(3 * m.F.rows(), 3);
  s.F.resize(m.F.rows(), 3);
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      s.V.row(3 * f + k) = m.V.row(m.F(f, k));
      s.F(f, k) = 3 * f + k;
    }
  return s;
}

// Minimal binary STL reader for test data only (the project's mesh I/O lives elsewhere).
Mesh read_binary_stl_soup(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() >= 84);
  std::uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  REQUIRE(bytes.size() >= 84 + 50 * static_cast<size_t>(n));
  Mesh soup;
  soup.V.resize(3 * n, 3);
  soup.F.resize(n, 3);
  for (std::uint32_t t = 0; t < n; ++t) {
    const char* rec = bytes.data() + 84 + 50 * static_cast<size_t>(t) + 12;
    for (int k = 0; k < 3; ++k) {
      float p[3];
      std::memcpy(p, rec + 12 * k, 12);
      soup.V.row(3 * t + k) << p[0], p[1], p[2];
      soup.F(t, k) = static_cast<int>(3 * t + k);
    }
  }
  return soup;
}

}  // namespace

TEST_CASE("weld_vertices: a soup welds back to the indexed mesh, in first-use order") {
  const Mesh m = icosphere(2);
  Mesh soup = to_soup(m);
  pm::Rng rng(9);
  for (Eigen::Index v = 0; v < soup.V.rows(); ++v) {
    soup.V.row(v) +=
        1e-7 * Eigen::RowVector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  }
  const WeldResult w = weld_vertices(soup, {1e-5});
  CHECK(w.mesh.V.rows() == m.V.rows());
  CHECK(w.merged_vertices == soup.V.rows() - m.V.rows());
  CHECK(check_mesh(w.mesh).fe_ready());
  // Kept vertices are the first soup copy of each, in soup order.
  for (Eigen::Index v = 0; v < soup.V.rows(); ++v) {
    const int n = w.old_to_new[static_cast<size_t>(v)];
    CHECK((w.mesh.V.row(n) - soup.V.row(v)).norm() < 1e-5);
  }
  for (int f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      CHECK(w.mesh.F(f, k) == w.old_to_new[static_cast<size_t>(3 * f + k)]);
  // Same input -> same output.
  const WeldResult again = weld_vertices(soup, {1e-5});
  CHECK(again.mesh.V == w.mesh.V);
  CHECK(again.mesh.F == w.mesh.F);
}

TEST_CASE("weld_vertices: tolerance, no chaining, bad options") {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 0.8, 0, 0, 1.6, 0, 0, 5, 0, 0;
  m.F.resize(1, 3);
  m.F << 0, 2, 3;
  const WeldResult w = weld_vertices(m, {1.0});
  // 1 is within 1.0 of 0; 2 is within 1.0 of 1 but not of 0, so it stays.
  CHECK(w.old_to_new == std::vector<int>{0, 0, 1, 2});
  CHECK(w.merged_vertices == 1);
  CHECK_THROWS_AS(weld_vertices(m, {0.0}), pm::InputError);
  CHECK_THROWS_AS(weld_vertices(m, {-1.0}), pm::InputError);
  Mesh bad = m;
  bad.F(0, 0) = 7;
  CHECK_THROWS_AS(weld_vertices(bad), pm::InputError);
}

TEST_CASE("remove_degenerate/duplicate faces and unreferenced vertices") {
  Mesh m = icosphere(1);
  const Eigen::Index nf = m.F.rows(), nv = m.V.rows();
  m.V.conservativeResize(nv + 2, 3);
  m.V.row(nv) = (m.V.row(0) + m.V.row(1)) / 2;
  m.V.row(nv + 1) << 3, 3, 3;
  m.F.conservativeResize(nf + 3, 3);
  m.F.row(nf) << 2, 2, 3;
  m.F.row(nf + 1) << 0, int(nv), 1;
  m.F.row(nf + 2) = m.F.row(0).reverse();
  const FaceRemovalResult d = remove_degenerate_faces(m);
  CHECK(d.removed_faces == 2);
  CHECK(d.mesh.F.rows() == nf + 1);
  const FaceRemovalResult u = remove_duplicate_faces(d.mesh);
  CHECK(u.removed_faces == 1);
  CHECK(u.mesh.F == icosphere(1).F);
  const VertexRemovalResult r = remove_unreferenced_vertices(u.mesh);
  CHECK(r.removed_vertices == 2);
  CHECK(r.mesh.V == icosphere(1).V);
  CHECK(r.old_to_new[static_cast<size_t>(nv + 1)] == -1);
  // Removing from the middle re-indexes faces onto the same positions.
  Mesh gap = icosphere(1);
  gap.V.conservativeResize(nv + 1, 3);
  gap.V.row(nv) = gap.V.row(0);
  gap.V.row(0) << 7, 7, 7;
  for (Eigen::Index i = 0; i < gap.F.size(); ++i)
    if (gap.F.data()[i] == 0) gap.F.data()[i] = int(nv);
  const VertexRemovalResult g = remove_unreferenced_vertices(gap);
  CHECK(g.removed_vertices == 1);
  CHECK(signed_volume(g.mesh) == doctest::Approx(signed_volume(icosphere(1))));
}

TEST_CASE("orient_outward: a flipped face is fixed, a reversed sphere turned outward") {
  const Mesh s = icosphere(3);
  Mesh one = s;
  std::swap(one.F(11, 1), one.F(11, 2));
  CHECK(!check_mesh(one).consistently_oriented);
  const OrientResult o1 = orient_outward(one);
  CHECK(o1.flipped_faces == 1);
  CHECK(o1.conflicting_edges == 0);
  CHECK(o1.mesh.F == s.F);
  CHECK(check_mesh(o1.mesh).fe_ready());

  Mesh reversed = s;
  reversed.F.col(1).swap(reversed.F.col(2));
  CHECK(!check_mesh(reversed).outward);
  const OrientResult o2 = orient_outward(reversed);
  CHECK(o2.flipped_components == 1);
  CHECK(o2.flipped_faces == s.F.rows());
  CHECK(o2.mesh.F == s.F);

  // Random flips, starting from a flipped face 0.
  pm::Rng rng(5);
  Mesh random = s;
  for (int f = 0; f < s.F.rows(); ++f)
    if (f == 0 || rng.uniform() < 0.3) std::swap(random.F(f, 1), random.F(f, 2));
  const OrientResult o3 = orient_outward(random);
  CHECK(o3.mesh.F == s.F);
  CHECK(orient_outward(s).flipped_faces == 0);
}

TEST_CASE("orient_outward: a Moebius strip cannot be made consistent") {
  const int n = 12;
  Mesh m;
  m.V.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double u = 2 * 3.141592653589793 * i / n;
    for (int s = 0; s < 2; ++s) {
      const double w = s == 0 ? -0.3 : 0.3;
      m.V.row(2 * i + s) << (1 + w * std::cos(u / 2)) * std::cos(u),
          (1 + w * std::cos(u / 2)) * std::sin(u), w * std::sin(u / 2);
    }
  }
  m.F.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1;
    // The last strip joins with a half twist: bottom meets top.
    const int c = i + 1 < n ? 2 * (i + 1) : 1, d = i + 1 < n ? 2 * (i + 1) + 1 : 0;
    m.F.row(2 * i) << a, c, b;
    m.F.row(2 * i + 1) << b, c, d;
  }
  const OrientResult o = orient_outward(m);
  CHECK(o.conflicting_edges >= 1);
  CHECK(!check_mesh(o.mesh).consistently_oriented);
}

TEST_CASE("keep_largest_component and the full repair pipeline") {
  const Mesh small = icosphere(1), big = icosphere(3);
  Mesh two;
  two.V.resize(small.V.rows() + big.V.rows(), 3);
  two.V << small.V, (big.V.rowwise() + Eigen::RowVector3d(4, 0, 0));
  two.F.resize(small.F.rows() + big.F.rows(), 3);
  two.F << small.F, (big.F.array() + int(small.V.rows())).matrix();
  const ComponentResult c = keep_largest_component(two);
  CHECK(c.removed_components == 1);
  CHECK(c.removed_faces == small.F.rows());
  CHECK(c.mesh.V.rows() == big.V.rows());
  CHECK(c.mesh.F == big.F);

  // A reversed, duplicated, soup-stored sphere with debris repairs to the clean sphere.
  Mesh messy = to_soup(two);
  messy.F.col(1).swap(messy.F.col(2));
  messy.F.conservativeResize(messy.F.rows() + 1, 3);
  messy.F.row(messy.F.rows() - 1) = messy.F.row(100);
  const RepairResult r = repair_mesh(messy);
  CHECK(r.report.duplicate_faces == 1);
  CHECK(r.report.removed_components == 1);
  CHECK(r.report.flipped_components == 1);
  CHECK(r.mesh.V.rows() == big.V.rows());
  CHECK(check_mesh(r.mesh).fe_ready());
  CHECK(signed_volume(r.mesh) == doctest::Approx(signed_volume(big)));
}

TEST_CASE("repair_mesh: the real organ STL soups become FE-ready" * pm::test::needs_shared_data()) {
  struct Case {
    const char* file;
    int vertices;
    double millilitres;  // from the data README
  };
  for (const Case& c :
       {Case{"hra_male_bladder.stl", 2332, 73.0}, Case{"hra_female_uterus.stl", 7502, 24.8},
        Case{"hra_male_rectum.stl", 572, 146.0}}) {
    const Mesh soup =
        read_binary_stl_soup(pm::test::shared_data(std::string("real/meshes/") + c.file));
    CHECK(!check_mesh(soup).fe_ready());
    const RepairResult r = repair_mesh(soup, {1e-6, 1e-10});
    const MeshReport rep = check_mesh(r.mesh);
    INFO(c.file << ": " << rep.summary());
    CHECK(r.mesh.V.rows() == c.vertices);
    CHECK(rep.fe_ready());
    CHECK(rep.signed_volume / 1000.0 == doctest::Approx(c.millilitres).epsilon(0.01));
  }
}

TEST_CASE("repair steps accept an empty mesh") {
  const RepairResult r = repair_mesh(Mesh{});
  CHECK(r.mesh.V.rows() == 0);
  CHECK(r.mesh.F.rows() == 0);
  CHECK(!check_mesh(Mesh{}).fe_ready());
}
