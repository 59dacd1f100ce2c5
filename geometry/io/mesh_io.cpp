#include "geometry/io/mesh_io.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "common/error.h"
#include "geometry/mesh_checks.h"
#include "geometry/self_intersection.h"

namespace pm::geo {

// The binary readers and writers assume a little-endian host and swap for big-endian files.
static_assert(std::endian::native == std::endian::little, "pelvimesh mesh I/O assumes a little-endian host");

namespace {

enum class Format { stl, obj, ply, off, vtk };

Format format_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".stl") return Format::stl;
  if (ext == ".obj") return Format::obj;
  if (ext == ".ply") return Format::ply;
  if (ext == ".off") return Format::off;
  if (ext == ".vtk") return Format::vtk;
  throw InputError(path + ": unknown mesh extension (expected .stl, .obj, .ply, .off or .vtk)");
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

}  // namespace

Mesh read_mesh(const std::string& path) {
  const Format format = format_of(path);
  const Bytes data = read_file(path);
  switch (format) {
    case Format::stl: return read_stl(data, path);
    case Format::obj: return read_obj(data, path);
    case Format::ply: return read_ply(data, path);
    case Format::off: return read_off(data, path);
    case Format::vtk: return read_vtk(data, path);
  }
  PELVIMESH_ASSERT(false);
  return {};
}

void check_coordinates_mm(const Mesh& mesh, const std::string& path, double max_abs_mm) {
  const double largest = mesh.V.size() ? mesh.V.cwiseAbs().maxCoeff() : 0.0;
  if (!(largest <= max_abs_mm)) {
    char text[128];
    std::snprintf(text, sizeof text, "coordinates up to %.3g mm, beyond the +-%.3g mm of an organ surface in mm", largest,
                  max_abs_mm);
    throw FileError(path, text);
  }
}

void write_mesh(const std::string& path, const Mesh& mesh, const MeshWriteOptions& options) {
  const Format format = format_of(path);
  io_detail::check_write_mesh(mesh, path);
  if (format == Format::stl) {
    io_detail::check_fits_float(mesh, path);
    io_detail::check_survives_float(mesh, path);
  }
  Bytes bytes;
  switch (format) {
    case Format::stl: bytes = write_stl(mesh, options.encoding); break;
    case Format::ply: bytes = write_ply(mesh, options.encoding); break;
    case Format::vtk: bytes = write_vtk(mesh, options.encoding); break;
    case Format::obj:
    case Format::off:
      if (options.encoding == MeshEncoding::binary) throw InputError(path + ": OBJ and OFF have no binary encoding");
      bytes = format == Format::obj ? write_obj(mesh) : write_off(mesh);
      break;
  }
  write_file_atomic(path, bytes);
}

namespace io_detail {

void ByteCursor::need(std::size_t n) const {
  if (n > remaining()) fail("truncated file");
}

void ByteCursor::fail(const std::string& problem) const { throw FileError(path_, problem); }

std::string_view ByteCursor::line() {
  if (at_end()) fail("truncated file");
  const char* begin = reinterpret_cast<const char*>(data_.data()) + pos_;
  std::size_t n = 0;
  while (pos_ + n < data_.size() && data_[pos_ + n] != '\n') ++n;
  pos_ += n + (pos_ + n < data_.size() ? 1 : 0);
  if (n > 0 && begin[n - 1] == '\r') --n;
  return {begin, n};
}

bool ByteCursor::skip_space() {
  while (!at_end() && is_space(static_cast<char>(data_[pos_]))) ++pos_;
  return !at_end();
}

std::string_view ByteCursor::token() {
  if (!skip_space()) fail("truncated file");
  const char* begin = reinterpret_cast<const char*>(data_.data()) + pos_;
  std::size_t n = 0;
  while (pos_ < data_.size() && !is_space(static_cast<char>(data_[pos_]))) ++pos_, ++n;
  return {begin, n};
}

std::vector<std::string_view> split_tokens(std::string_view line, bool hash_comments) {
  if (hash_comments) line = line.substr(0, line.find('#'));
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j])) ++j;
    if (j > i) tokens.push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens;
}

double parse_double(std::string_view token, const std::string& path) {
  std::string_view t = token;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec != std::errc() || end != t.data() + t.size() || t.empty())
    throw FileError(path, "bad number '" + std::string(token.substr(0, 40)) + "'");
  return value;
}

long long parse_int(std::string_view token, const std::string& path) {
  std::string_view t = token;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  long long value = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec != std::errc() || end != t.data() + t.size() || t.empty())
    throw FileError(path, "bad integer '" + std::string(token.substr(0, 40)) + "'");
  return value;
}

namespace {
// An empty string when the mesh is fine, else the problem.
std::string mesh_problem(const Mesh& mesh) {
  if (mesh.V.rows() == 0) return "mesh has no vertices";
  if (mesh.F.rows() == 0) return "mesh has no faces";
  if (!mesh.V.allFinite()) return "non-finite vertex coordinate";
  const int n = static_cast<int>(mesh.V.rows());
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= n) return "face index out of range";
  return {};
}
}  // namespace

void check_read_mesh(const Mesh& mesh, const std::string& path) {
  const std::string problem = mesh_problem(mesh);
  if (!problem.empty()) throw FileError(path, problem);
}

void check_write_mesh(const Mesh& mesh, const std::string& what) {
  const std::string problem = mesh_problem(mesh);
  if (!problem.empty()) throw InputError(what + ": " + problem);
}

void check_fits_float(const Mesh& mesh, const std::string& what) {
  const double largest = mesh.V.size() ? mesh.V.cwiseAbs().maxCoeff() : 0.0;
  if (largest > std::numeric_limits<float>::max()) {
    char text[96];
    std::snprintf(text, sizeof text, ": coordinate %.3g does not fit the 32-bit floats of STL", largest);
    throw InputError(what + text);
  }
}

void check_survives_float(const Mesh& mesh, const std::string& what) {
  Mesh rounded = mesh;
  rounded.V = mesh.V.cast<float>().cast<double>();
  const double relative_area = MeshCheckOptions{}.degenerate_relative_area;
  // The rounded mesh first: when it has neither problem (always, near the origin), the mesh
  // itself need not be searched.
  const std::size_t degenerate = degenerate_faces(rounded, relative_area).size();
  const std::size_t crossing = self_intersections(rounded).size();
  if (degenerate == 0 && crossing == 0) return;
  const std::size_t degenerate_before = degenerate_faces(mesh, relative_area).size();
  const std::size_t crossing_before = self_intersections(mesh).size();
  if (degenerate <= degenerate_before && crossing <= crossing_before) return;
  char text[256];
  std::snprintf(text, sizeof text,
                ": rounded to the 32-bit floats of STL (coordinates up to %.3g mm) the surface would have %zu degenerate "
                "faces and %zu crossing face pairs, against %zu and %zu; write .obj, .ply or .vtk",
                mesh.V.cwiseAbs().maxCoeff(), degenerate, crossing, degenerate_before, crossing_before);
  throw InputError(what + text);
}

void append_text(Bytes& out, std::string_view text) { out.insert(out.end(), text.begin(), text.end()); }

void append_format(Bytes& out, const char* format, ...) {
  char buffer[256];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(buffer, sizeof(buffer), format, args);
  va_end(args);
  PELVIMESH_ASSERT(n >= 0 && n < static_cast<int>(sizeof(buffer)));
  out.insert(out.end(), buffer, buffer + n);
}

}  // namespace io_detail
}  // namespace pm::geo
