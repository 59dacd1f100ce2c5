// Wavefront OBJ: "v x y z [w]" and "f" records; face corners may be "v", "v/vt", "v//vn" or
// "v/vt/vn", 1-based, negative = relative to the vertices read so far. Polygons are
// fan-triangulated; every other record (vt, vn, g, o, s, usemtl, mtllib, l, ...) is ignored.
#include <vector>

#include "common/error.h"
#include "geometry/io/mesh_io.h"

namespace pm::geo {

Mesh read_obj(const Bytes& data, const std::string& path) {
  io_detail::ByteCursor in(data, path);
  std::vector<double> coords;
  std::vector<int> corners;
  std::vector<int> polygon;
  while (!in.at_end()) {
    const auto tokens = io_detail::split_tokens(in.line(), true);
    if (tokens.empty()) continue;
    if (tokens[0] == "v") {
      if (tokens.size() < 4) in.fail("vertex record with fewer than 3 coordinates");
      for (int d = 1; d <= 3; ++d) coords.push_back(io_detail::parse_double(tokens[d], path));
    } else if (tokens[0] == "f") {
      if (tokens.size() < 4) in.fail("face with fewer than 3 corners");
      polygon.clear();
      const long long num_vertices = static_cast<long long>(coords.size() / 3);
      for (std::size_t c = 1; c < tokens.size(); ++c) {
        const long long k = io_detail::parse_int(tokens[c].substr(0, tokens[c].find('/')), path);
        const long long v = k > 0 ? k - 1 : num_vertices + k;
        if (k == 0 || v < 0 || v >= num_vertices) in.fail("face index out of range");
        polygon.push_back(static_cast<int>(v));
      }
      for (std::size_t c = 1; c + 1 < polygon.size(); ++c) {
        corners.push_back(polygon[0]);
        corners.push_back(polygon[c]);
        corners.push_back(polygon[c + 1]);
      }
    }
  }
  Mesh mesh;
  mesh.V = Eigen::Map<const MatX3d>(coords.data(), static_cast<Eigen::Index>(coords.size() / 3), 3);
  mesh.F = Eigen::Map<const MatX3i>(corners.data(), static_cast<Eigen::Index>(corners.size() / 3), 3);
  io_detail::check_read_mesh(mesh, path);
  return mesh;
}

Bytes write_obj(const Mesh& mesh) {
  io_detail::check_write_mesh(mesh, "write_obj");
  Bytes out;
  io_detail::append_text(out, "# pelvimesh surface\n");
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
    io_detail::append_format(out, "v %.17g %.17g %.17g\n", mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    io_detail::append_format(out, "f %d %d %d\n", mesh.F(f, 0) + 1, mesh.F(f, 1) + 1, mesh.F(f, 2) + 1);
  return out;
}

}  // namespace pm::geo
