// STL, binary and ASCII. Binary: 80-byte header, uint32 triangle count n, n records of
// (normal, 3 vertices as float32 little endian, uint16 attribute); a file is binary exactly when
// its size is 84 + 50 n, whatever its header says (many binary files begin with "solid").
#include <array>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "common/error.h"
#include "geometry/io/mesh_io.h"

namespace pm::geo {
namespace {

using io_detail::ByteCursor;

// Welds exactly equal corners, numbering vertices in order of first occurrence.
Mesh weld(const std::vector<std::array<double, 3>>& corners) {
  std::map<std::array<double, 3>, int> id;
  std::vector<int> corner_vertex(corners.size());
  std::vector<const std::array<double, 3>*> unique;
  for (std::size_t c = 0; c < corners.size(); ++c) {
    const auto [it, inserted] = id.emplace(corners[c], static_cast<int>(unique.size()));
    if (inserted) unique.push_back(&it->first);
    corner_vertex[c] = it->second;
  }
  Mesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(unique.size()), 3);
  for (std::size_t v = 0; v < unique.size(); ++v)
    for (int d = 0; d < 3; ++d) mesh.V(static_cast<Eigen::Index>(v), d) = (*unique[v])[d];
  mesh.F.resize(static_cast<Eigen::Index>(corners.size() / 3), 3);
  for (std::size_t c = 0; c < corners.size(); ++c) mesh.F(static_cast<Eigen::Index>(c / 3), c % 3) = corner_vertex[c];
  return mesh;
}

void check_corner(const std::array<double, 3>& p, const std::string& path) {
  for (double x : p)
    if (!std::isfinite(x)) throw FileError(path, "non-finite vertex coordinate");
}

Mesh read_binary(const Bytes& data, const std::string& path, std::uint32_t n) {
  ByteCursor in(data, path);
  in.need(84);
  for (int i = 0; i < 84; ++i) in.binary<std::uint8_t>(false);
  std::vector<std::array<double, 3>> corners;
  corners.reserve(3 * static_cast<std::size_t>(n));
  for (std::uint32_t t = 0; t < n; ++t) {
    for (int i = 0; i < 3; ++i) in.binary<float>(false);  // stored normal: recomputed by users
    for (int c = 0; c < 3; ++c) {
      std::array<double, 3> p;
      for (double& x : p) x = in.binary<float>(false);
      check_corner(p, path);
      corners.push_back(p);
    }
    in.binary<std::uint16_t>(false);
  }
  return weld(corners);
}

Mesh read_ascii(const Bytes& data, const std::string& path) {
  ByteCursor in(data, path);
  std::vector<std::array<double, 3>> corners;
  if (in.token() != "solid") in.fail("not an STL file (no 'solid' and size is not 84 + 50 n)");
  in.line();  // the solid's name
  int corners_in_facet = -1;  // -1: outside a facet
  bool closed = false;
  while (in.skip_space()) {
    const std::string_view t = in.token();
    if (t == "facet") {
      if (corners_in_facet != -1) in.fail("'facet' inside a facet");
      corners_in_facet = 0;
      closed = false;  // a facet after an 'endsolid' needs its own
      in.line();  // "normal nx ny nz"
    } else if (t == "vertex") {
      if (corners_in_facet < 0 || corners_in_facet >= 3) in.fail("vertex outside a facet or more than 3 in a facet");
      std::array<double, 3> p;
      for (double& x : p) x = io_detail::parse_double(in.token(), path);
      check_corner(p, path);
      corners.push_back(p);
      ++corners_in_facet;
    } else if (t == "endfacet") {
      if (corners_in_facet != 3) in.fail("facet without exactly 3 vertices");
      corners_in_facet = -1;
    } else if (t == "outer" || t == "endloop") {
      if (t == "outer") in.token();  // "loop"
    } else if (t == "endsolid") {
      if (corners_in_facet != -1) in.fail("'endsolid' inside a facet");
      closed = true;
      if (!in.at_end()) in.line();
    } else if (t == "solid") {
      closed = false;
      in.line();
    } else {
      in.fail("unexpected token '" + std::string(t.substr(0, 40)) + "'");
    }
  }
  if (!closed || corners_in_facet != -1) in.fail("truncated file (no 'endsolid' after the last facet)");
  return weld(corners);
}

}  // namespace

Mesh read_stl(const Bytes& data, const std::string& path) {
  Mesh mesh;
  if (data.size() >= 84) {
    ByteCursor header(data, path);
    for (int i = 0; i < 80; ++i) header.binary<std::uint8_t>(false);
    const std::uint32_t n = header.binary<std::uint32_t>(false);
    if (data.size() == 84 + 50 * static_cast<std::uint64_t>(n)) {
      mesh = read_binary(data, path, n);
      io_detail::check_read_mesh(mesh, path);
      return mesh;
    }
  }
  std::size_t i = 0;
  while (i < data.size() && (data[i] == ' ' || data[i] == '\t' || data[i] == '\n' || data[i] == '\r')) ++i;
  const bool ascii = data.size() - i >= 5 && std::string_view(reinterpret_cast<const char*>(data.data()) + i, 5) == "solid";
  if (!ascii) {
    if (data.size() < 84) throw FileError(path, "truncated file (shorter than a binary STL header)");
    throw FileError(path, "binary STL size does not match its triangle count (truncated or corrupt)");
  }
  mesh = read_ascii(data, path);
  io_detail::check_read_mesh(mesh, path);
  return mesh;
}

Bytes write_stl(const Mesh& mesh, MeshEncoding encoding) {
  io_detail::check_write_mesh(mesh, "write_stl");
  io_detail::check_fits_float(mesh, "write_stl");
  Bytes out;
  auto normal = [&](Eigen::Index f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  };
  if (encoding == MeshEncoding::ascii) {
    io_detail::append_text(out, "solid pelvimesh\n");
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const Eigen::Vector3d n = normal(f);
      io_detail::append_format(out, "facet normal %.9g %.9g %.9g\n outer loop\n", n.x(), n.y(), n.z());
      for (int c = 0; c < 3; ++c) {
        const auto p = mesh.V.row(mesh.F(f, c));
        io_detail::append_format(out, "  vertex %.9g %.9g %.9g\n", static_cast<double>(static_cast<float>(p(0))),
                                 static_cast<double>(static_cast<float>(p(1))), static_cast<double>(static_cast<float>(p(2))));
      }
      io_detail::append_text(out, " endloop\nendfacet\n");
    }
    io_detail::append_text(out, "endsolid pelvimesh\n");
    return out;
  }
  // The header must not begin with "solid", or naive readers take the file for ASCII.
  std::string header = "pelvimesh binary STL";
  header.resize(80, ' ');
  io_detail::append_text(out, header);
  io_detail::append_binary(out, static_cast<std::uint32_t>(mesh.F.rows()), false);
  out.reserve(84 + 50 * static_cast<std::size_t>(mesh.F.rows()));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d n = normal(f);
    for (int d = 0; d < 3; ++d) io_detail::append_binary(out, static_cast<float>(n(d)), false);
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d) io_detail::append_binary(out, static_cast<float>(mesh.V(mesh.F(f, c), d)), false);
    io_detail::append_binary(out, std::uint16_t{0}, false);
  }
  return out;
}

}  // namespace pm::geo
