// Reading and writing triangle surfaces: STL, OBJ, PLY, OFF and legacy VTK polydata.
//
//   read_mesh / write_mesh choose the format by the file extension (case-insensitive):
//   .stl .obj .ply .off .vtk. An unknown extension throws InputError naming the path.
//
// Every reader returns a Mesh with V #V x 3 and F #F x 3 (polygons fan-triangulated:
// (p0, p1, p2), (p0, p2, p3), ...) and throws FileError(path, problem) on: a truncated file, a bad
// count or header, a face index out of range, a non-finite coordinate, or an empty result (no
// vertex or no face). STL stores no shared vertices: exactly equal coordinates are welded on read
// in first-occurrence order, so the result is deterministic.
//
// Writers go through write_file_atomic, at full precision: %.9g for float formats (STL), %.17g or
// raw double for the others, so double-capable formats round-trip bit for bit. Writing a mesh
// with no face, an index out of range or a non-finite coordinate throws InputError, and so does
// writing an STL with a coordinate beyond the float range (it would be stored as infinity).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "common/file_io.h"
#include "common/limits.h"
#include "geometry/mesh.h"

namespace pm::geo {

// format_default: STL binary, PLY binary little endian, VTK ASCII (legacy 4.2), OBJ and OFF
// ASCII. binary is refused (InputError) for the text-only formats OBJ and OFF.
enum class MeshEncoding { format_default, ascii, binary };

struct MeshWriteOptions {
  MeshEncoding encoding = MeshEncoding::format_default;
};

Mesh read_mesh(const std::string& path);

// Throws FileError(path, ...) when a coordinate lies beyond +-max_abs_mm (default
// max_coordinate_mm, 1 km): not an organ surface in mm, and work sized by it (grids, Gmsh) would
// not end.
void check_coordinates_mm(const Mesh& mesh, const std::string& path, double max_abs_mm = max_coordinate_mm);
// STL stores 32-bit floats: write_mesh refuses (InputError naming the path) a mesh that rounding
// to them would leave with more degenerate faces or crossing face pairs than it has, so that what
// a command checked is what the file holds. The other formats store the doubles exactly.
void write_mesh(const std::string& path, const Mesh& mesh, const MeshWriteOptions& options = {});

// Per-format codecs over bytes already in memory; `path` only names the file in errors.
Mesh read_stl(const Bytes& data, const std::string& path);
Mesh read_obj(const Bytes& data, const std::string& path);
Mesh read_ply(const Bytes& data, const std::string& path);
Mesh read_off(const Bytes& data, const std::string& path);
Mesh read_vtk(const Bytes& data, const std::string& path);
Bytes write_stl(const Mesh& mesh, MeshEncoding encoding);  // binary unless ascii
Bytes write_obj(const Mesh& mesh);
Bytes write_ply(const Mesh& mesh, MeshEncoding encoding);  // binary little endian unless ascii
Bytes write_off(const Mesh& mesh);
Bytes write_vtk(const Mesh& mesh, MeshEncoding encoding);  // ascii unless binary (big endian)

// Internal helpers shared by the format files (not for use elsewhere).
namespace io_detail {

// A bounds-checked cursor over a byte buffer; every read past the end throws
// FileError(path, "truncated file").
class ByteCursor {
public:
  ByteCursor(const Bytes& data, const std::string& path) : data_(data), path_(path) {}

  bool at_end() const { return pos_ >= data_.size(); }
  std::size_t pos() const { return pos_; }
  void seek(std::size_t pos) { pos_ = pos < data_.size() ? pos : data_.size(); }
  std::size_t remaining() const { return data_.size() - pos_; }
  const std::string& path() const { return path_; }

  // The next line without its '\n' (and trailing '\r'); throws at end of data.
  std::string_view line();
  // Skips ASCII whitespace; returns false at end of data.
  bool skip_space();
  // The next whitespace-delimited token; throws at end of data.
  std::string_view token();
  // Raw binary values of `n` bytes, byte-swapped from the file's endianness.
  template <class T>
  T binary(bool big_endian) {
    need(sizeof(T));
    unsigned char b[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i)
      b[i] = data_[pos_ + (big_endian ? sizeof(T) - 1 - i : i)];
    pos_ += sizeof(T);
    T value;
    static_assert(sizeof(value) == sizeof(b));
    std::memcpy(&value, b, sizeof(T));
    return value;
  }
  void need(std::size_t n) const;
  [[noreturn]] void fail(const std::string& problem) const;

private:
  const Bytes& data_;
  std::string path_;
  std::size_t pos_ = 0;
};

// Whitespace-split tokens of one line, stopping at a '#' comment when `hash_comments`.
std::vector<std::string_view> split_tokens(std::string_view line, bool hash_comments);

// Strict number parsing of a whole token; throws FileError(path, "bad number '<tok>'").
double parse_double(std::string_view token, const std::string& path);
long long parse_int(std::string_view token, const std::string& path);

// Throws FileError unless the mesh is non-empty, finite, and every index is in range.
void check_read_mesh(const Mesh& mesh, const std::string& path);
// Throws InputError("<what>: ...") under the same conditions, for writers.
void check_write_mesh(const Mesh& mesh, const std::string& what);
// Throws InputError("<what>: ...") when a coordinate does not fit a float (STL's storage).
void check_fits_float(const Mesh& mesh, const std::string& what);
// Throws InputError("<what>: ...") when the mesh rounded to floats has more degenerate faces
// (mesh_checks.h's rule) or crossing face pairs (self_intersection.h) than the mesh itself.
void check_survives_float(const Mesh& mesh, const std::string& what);

// Appends printf-formatted text to a byte buffer.
void append_text(Bytes& out, std::string_view text);
void append_format(Bytes& out, const char* format, ...) __attribute__((format(printf, 2, 3)));

// Appends the raw bytes of `value` in the requested endianness.
template <class T>
void append_binary(Bytes& out, T value, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(b[big_endian ? sizeof(T) - 1 - i : i]);
}

}  // namespace io_detail
}  // namespace pm::geo
