// Legacy VTK polydata (ASCII or BINARY; binary data is big endian).
// Reads POINTS (float or double) and POLYGONS, both in the classic form
// "POLYGONS n size" + n records "k i0 .. i(k-1)" and the 5.1 form "POLYGONS n_offsets n_conn"
// + "OFFSETS type" + "CONNECTIVITY type". VERTICES, LINES and TRIANGLE_STRIPS are skipped,
// METADATA blocks are skipped, and reading stops at POINT_DATA, CELL_DATA or FIELD.
// Writes "# vtk DataFile Version 4.2" polydata with double POINTS.
#include <vector>

#include "common/error.h"
#include "geometry/io/mesh_io.h"

namespace pm::geo {
namespace {

using io_detail::ByteCursor;

enum class VtkType { float32, float64, int32, int64 };

VtkType parse_type(std::string_view t, const ByteCursor& in) {
  if (t == "float") return VtkType::float32;
  if (t == "double") return VtkType::float64;
  if (t == "int" || t == "unsigned_int") return VtkType::int32;
  if (t == "vtktypeint64" || t == "long" || t == "vtkIdType" || t == "unsigned_long") return VtkType::int64;
  in.fail("unsupported VTK data type '" + std::string(t.substr(0, 40)) + "'");
}

struct Reader {
  ByteCursor& in;
  bool binary;

  double value(VtkType type) {
    if (!binary) return io_detail::parse_double(in.token(), in.path());
    switch (type) {
      case VtkType::float32: return in.binary<float>(true);
      case VtkType::float64: return in.binary<double>(true);
      case VtkType::int32: return in.binary<std::int32_t>(true);
      case VtkType::int64: return static_cast<double>(in.binary<std::int64_t>(true));
    }
    PELVIMESH_ASSERT(false);
    return 0.0;
  }
  long long integer(VtkType type) {
    if (!binary) return io_detail::parse_int(in.token(), in.path());
    if (type == VtkType::int32) return in.binary<std::int32_t>(true);
    if (type == VtkType::int64) return in.binary<std::int64_t>(true);
    in.fail("VTK cell data must be integers");
  }
  // The next section header line, as tokens (blank lines skipped); empty at end of data.
  std::vector<std::string_view> header() {
    while (in.skip_space()) {
      auto t = io_detail::split_tokens(in.line(), false);
      if (!t.empty()) return t;
    }
    return {};
  }
  long long count(std::string_view token, long long bound) {
    const long long n = io_detail::parse_int(token, in.path());
    if (n < 0 || n > bound) in.fail("bad count");
    return n;
  }
};

void add_polygon(const std::vector<long long>& polygon, long long num_vertices, std::vector<int>& corners, const ByteCursor& in) {
  if (polygon.size() < 3) in.fail("polygon with fewer than 3 corners");
  for (long long v : polygon)
    if (v < 0 || v >= num_vertices) in.fail("face index out of range");
  for (std::size_t c = 1; c + 1 < polygon.size(); ++c) {
    corners.push_back(static_cast<int>(polygon[0]));
    corners.push_back(static_cast<int>(polygon[c]));
    corners.push_back(static_cast<int>(polygon[c + 1]));
  }
}

}  // namespace

Mesh read_vtk(const Bytes& data, const std::string& path) {
  ByteCursor in(data, path);
  if (in.line().substr(0, 22) != "# vtk DataFile Version") in.fail("not a legacy VTK file");
  in.line();  // title
  const auto encoding = io_detail::split_tokens(in.line(), false);
  if (encoding.size() != 1 || (encoding[0] != "ASCII" && encoding[0] != "BINARY")) in.fail("expected ASCII or BINARY");
  Reader r{in, encoding[0] == "BINARY"};
  const auto dataset = r.header();
  if (dataset.size() != 2 || dataset[0] != "DATASET" || dataset[1] != "POLYDATA") in.fail("expected DATASET POLYDATA");

  const long long bound = static_cast<long long>(data.size());  // every value takes >= 1 byte
  Mesh mesh;
  bool have_points = false;
  std::vector<int> corners;
  std::vector<long long> polygon;
  for (auto t = r.header(); !t.empty(); t = r.header()) {
    const std::string_view key = t[0];
    if (key == "POINTS" && t.size() == 3) {
      const long long n = r.count(t[1], bound);
      const VtkType type = parse_type(t[2], in);
      if (type != VtkType::float32 && type != VtkType::float64) in.fail("POINTS must be float or double");
      mesh.V.resize(n, 3);
      for (long long v = 0; v < n; ++v)
        for (int d = 0; d < 3; ++d) mesh.V(v, d) = r.value(type);
      have_points = true;
    } else if ((key == "POLYGONS" || key == "VERTICES" || key == "LINES" || key == "TRIANGLE_STRIPS") && t.size() == 3) {
      const bool keep = key == "POLYGONS";
      if (keep && !have_points) in.fail("POLYGONS before POINTS");
      const long long n = r.count(t[1], bound);
      const long long size = r.count(t[2], bound);
      const std::size_t data_start = in.pos();
      const auto next = r.header();
      if (next.size() == 2 && next[0] == "OFFSETS") {
        // VTK 5.1: n offsets (cells + 1), then `size` connectivity entries.
        const VtkType offset_type = parse_type(next[1], in);
        std::vector<long long> offsets(static_cast<std::size_t>(n));
        for (auto& o : offsets) o = r.integer(offset_type);
        const auto conn_header = r.header();
        if (conn_header.size() != 2 || conn_header[0] != "CONNECTIVITY") in.fail("expected CONNECTIVITY");
        const VtkType conn_type = parse_type(conn_header[1], in);
        std::vector<long long> conn(static_cast<std::size_t>(size));
        for (auto& c : conn) c = r.integer(conn_type);
        if (n > 0 && (offsets.front() != 0 || offsets.back() != size)) in.fail("bad OFFSETS");
        for (long long cell = 0; cell + 1 < n; ++cell) {
          if (offsets[cell + 1] < offsets[cell]) in.fail("bad OFFSETS");
          if (!keep) continue;
          polygon.assign(conn.begin() + offsets[cell], conn.begin() + offsets[cell + 1]);
          add_polygon(polygon, mesh.V.rows(), corners, in);
        }
        continue;
      }
      // Classic form: n records "k i0 .. i(k-1)" (int32 in binary), `size` integers in all.
      in.seek(data_start);
      long long used = 0;
      for (long long cell = 0; cell < n; ++cell) {
        const long long k = r.integer(VtkType::int32);
        used += 1 + k;
        if (k < 0 || used > size) in.fail("POLYGONS size does not match its records");
        polygon.resize(static_cast<std::size_t>(k));
        for (auto& v : polygon) v = r.integer(VtkType::int32);
        if (keep) add_polygon(polygon, mesh.V.rows(), corners, in);
      }
      if (used != size) in.fail("POLYGONS size does not match its records");
    } else if (key == "METADATA") {
      while (!in.at_end() && !io_detail::split_tokens(in.line(), false).empty()) {
      }
    } else if (key == "POINT_DATA" || key == "CELL_DATA" || key == "FIELD") {
      break;
    } else {
      in.fail("unsupported VTK section '" + std::string(key.substr(0, 40)) + "'");
    }
  }
  mesh.F = Eigen::Map<const MatX3i>(corners.data(), static_cast<Eigen::Index>(corners.size() / 3), 3);
  io_detail::check_read_mesh(mesh, path);
  return mesh;
}

Bytes write_vtk(const Mesh& mesh, MeshEncoding encoding) {
  io_detail::check_write_mesh(mesh, "write_vtk");
  const bool binary = encoding == MeshEncoding::binary;
  const long long nv = mesh.V.rows(), nf = mesh.F.rows();
  Bytes out;
  io_detail::append_format(out, "# vtk DataFile Version 4.2\npelvimesh surface\n%s\nDATASET POLYDATA\nPOINTS %lld double\n",
                           binary ? "BINARY" : "ASCII", nv);
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (binary)
      for (int d = 0; d < 3; ++d) io_detail::append_binary(out, mesh.V(v, d), true);
    else
      io_detail::append_format(out, "%.17g %.17g %.17g\n", mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
  }
  io_detail::append_format(out, "%sPOLYGONS %lld %lld\n", binary ? "\n" : "", nf, 4 * nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (binary) {
      io_detail::append_binary(out, std::int32_t{3}, true);
      for (int c = 0; c < 3; ++c) io_detail::append_binary(out, static_cast<std::int32_t>(mesh.F(f, c)), true);
    } else {
      io_detail::append_format(out, "3 %d %d %d\n", mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
    }
  }
  if (binary) io_detail::append_text(out, "\n");
  return out;
}

}  // namespace pm::geo
