// PLY (Stanford polygon format): ASCII, binary little endian and binary big endian.
// Reads element "vertex" (properties x, y, z of any numeric type; others skipped) and element
// "face" (list property "vertex_indices" or "vertex_index" with any integer count and index
// types; polygons fan-triangulated). Every other element and property is skipped by its type.
// Writes vertex x, y, z as double and faces as "list uchar int vertex_indices".
#include <vector>

#include "common/error.h"
#include "geometry/io/mesh_io.h"

namespace pm::geo {
namespace {

using io_detail::ByteCursor;

enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };
enum class Encoding { ascii, little, big };

struct Property {
  std::string name;
  Type type = Type::float32;
  bool is_list = false;
  Type count_type = Type::uint8;
};

struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> properties;
};

Type parse_type(std::string_view t, const ByteCursor& in) {
  if (t == "char" || t == "int8") return Type::int8;
  if (t == "uchar" || t == "uint8") return Type::uint8;
  if (t == "short" || t == "int16") return Type::int16;
  if (t == "ushort" || t == "uint16") return Type::uint16;
  if (t == "int" || t == "int32") return Type::int32;
  if (t == "uint" || t == "uint32") return Type::uint32;
  if (t == "float" || t == "float32") return Type::float32;
  if (t == "double" || t == "float64") return Type::float64;
  in.fail("unknown PLY property type '" + std::string(t.substr(0, 40)) + "'");
}

double read_value(ByteCursor& in, Type type, Encoding encoding) {
  if (encoding == Encoding::ascii) return io_detail::parse_double(in.token(), in.path());
  const bool big = encoding == Encoding::big;
  switch (type) {
    case Type::int8: return in.binary<std::int8_t>(big);
    case Type::uint8: return in.binary<std::uint8_t>(big);
    case Type::int16: return in.binary<std::int16_t>(big);
    case Type::uint16: return in.binary<std::uint16_t>(big);
    case Type::int32: return in.binary<std::int32_t>(big);
    case Type::uint32: return in.binary<std::uint32_t>(big);
    case Type::float32: return in.binary<float>(big);
    case Type::float64: return in.binary<double>(big);
  }
  PELVIMESH_ASSERT(false);
  return 0.0;
}

long long read_integer(ByteCursor& in, Type type, Encoding encoding) {
  const double x = read_value(in, type, encoding);
  // Range first: converting a double beyond long long is undefined.
  if (!(x >= -2147483648.0 && x <= 4294967295.0)) in.fail("bad integer in list");
  const long long i = static_cast<long long>(x);
  if (static_cast<double>(i) != x) in.fail("bad integer in list");
  return i;
}

std::vector<Element> read_header(ByteCursor& in, Encoding& encoding) {
  if (in.line() != "ply") in.fail("not a PLY file (no 'ply' magic)");
  std::vector<Element> elements;
  bool have_format = false;
  for (;;) {
    const auto t = io_detail::split_tokens(in.line(), false);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") break;
    if (t[0] == "format" && t.size() >= 2) {
      if (t[1] == "ascii") encoding = Encoding::ascii;
      else if (t[1] == "binary_little_endian") encoding = Encoding::little;
      else if (t[1] == "binary_big_endian") encoding = Encoding::big;
      else in.fail("unknown PLY format '" + std::string(t[1]) + "'");
      have_format = true;
    } else if (t[0] == "element" && t.size() == 3) {
      const long long count = io_detail::parse_int(t[2], in.path());
      // Every item takes at least one byte, which bounds honest counts by the file size.
      if (count < 0 || static_cast<unsigned long long>(count) > in.remaining()) in.fail("bad element count");
      elements.push_back({std::string(t[1]), count, {}});
    } else if (t[0] == "property" && !elements.empty()) {
      Property p;
      if (t.size() == 5 && t[1] == "list") {
        p = {std::string(t[4]), parse_type(t[3], in), true, parse_type(t[2], in)};
        if (p.count_type == Type::float32 || p.count_type == Type::float64) in.fail("PLY list count must be an integer type");
      } else if (t.size() == 3) {
        p = {std::string(t[2]), parse_type(t[1], in), false, Type::uint8};
      } else {
        in.fail("bad property line");
      }
      elements.back().properties.push_back(p);
    } else {
      in.fail("bad PLY header line '" + std::string(t[0].substr(0, 40)) + "'");
    }
  }
  if (!have_format) in.fail("PLY header without format line");
  return elements;
}

}  // namespace

Mesh read_ply(const Bytes& data, const std::string& path) {
  ByteCursor in(data, path);
  Encoding encoding = Encoding::ascii;
  const std::vector<Element> elements = read_header(in, encoding);
  Mesh mesh;
  std::vector<int> corners;
  std::vector<long long> polygon;
  bool have_vertices = false;
  for (const Element& element : elements) {
    const bool is_vertex = element.name == "vertex";
    const bool is_face = element.name == "face";
    int xyz[3] = {-1, -1, -1};
    int face_list = -1;
    for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
      const Property& prop = element.properties[p];
      if (is_vertex && !prop.is_list && prop.name.size() == 1 && prop.name[0] >= 'x' && prop.name[0] <= 'z') xyz[prop.name[0] - 'x'] = p;
      if (is_face && prop.is_list && (prop.name == "vertex_indices" || prop.name == "vertex_index")) face_list = p;
    }
    if (is_vertex) {
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) in.fail("vertex element without x, y, z");
      mesh.V.resize(element.count, 3);
      have_vertices = true;
    }
    if (is_face && face_list < 0) in.fail("face element without vertex_indices");
    if (is_face && !have_vertices) in.fail("face element before vertex element");
    for (long long item = 0; item < element.count; ++item) {
      for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
        const Property& prop = element.properties[p];
        if (!prop.is_list) {
          const double x = read_value(in, prop.type, encoding);
          for (int d = 0; d < 3; ++d)
            if (is_vertex && p == xyz[d]) mesh.V(item, d) = x;
          continue;
        }
        const long long n = read_integer(in, prop.count_type, encoding);
        if (n < 0) in.fail("negative list length");
        if (is_face && p == face_list) {
          if (n < 3) in.fail("face with fewer than 3 corners");
          polygon.clear();
          for (long long c = 0; c < n; ++c) {
            const long long v = read_integer(in, prop.type, encoding);
            if (v < 0 || v >= mesh.V.rows()) in.fail("face index out of range");
            polygon.push_back(v);
          }
          for (std::size_t c = 1; c + 1 < polygon.size(); ++c) {
            corners.push_back(static_cast<int>(polygon[0]));
            corners.push_back(static_cast<int>(polygon[c]));
            corners.push_back(static_cast<int>(polygon[c + 1]));
          }
        } else {
          for (long long c = 0; c < n; ++c) read_value(in, prop.type, encoding);
        }
      }
    }
  }
  mesh.F = Eigen::Map<const MatX3i>(corners.data(), static_cast<Eigen::Index>(corners.size() / 3), 3);
  io_detail::check_read_mesh(mesh, path);
  return mesh;
}

Bytes write_ply(const Mesh& mesh, MeshEncoding encoding) {
  io_detail::check_write_mesh(mesh, "write_ply");
  const bool ascii = encoding == MeshEncoding::ascii;
  Bytes out;
  io_detail::append_format(out,
                           "ply\nformat %s 1.0\ncomment pelvimesh surface\nelement vertex %lld\n"
                           "property double x\nproperty double y\nproperty double z\nelement face %lld\n"
                           "property list uchar int vertex_indices\nend_header\n",
                           ascii ? "ascii" : "binary_little_endian", static_cast<long long>(mesh.V.rows()),
                           static_cast<long long>(mesh.F.rows()));
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    if (ascii) io_detail::append_format(out, "%.17g %.17g %.17g\n", mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
    else
      for (int d = 0; d < 3; ++d) io_detail::append_binary(out, mesh.V(v, d), false);
  }
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    if (ascii) {
      io_detail::append_format(out, "3 %d %d %d\n", mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
    } else {
      out.push_back(3);
      for (int c = 0; c < 3; ++c) io_detail::append_binary(out, static_cast<std::int32_t>(mesh.F(f, c)), false);
    }
  }
  return out;
}

}  // namespace pm::geo
