// Object File Format: an optional "OFF" keyword (counts may follow it on the same line), a
// counts line "#V #F #E", #V lines "x y z ...", #F lines "n i0 .. i(n-1) [colour]", 0-based.
// '#' starts a comment; blank lines are skipped. Polygons are fan-triangulated.
#include <vector>

#include "common/error.h"
#include "geometry/io/mesh_io.h"

namespace pm::geo {
namespace {

// The next non-empty, comment-stripped line as tokens; throws at end of data.
std::vector<std::string_view> next_tokens(io_detail::ByteCursor& in) {
  for (;;) {
    auto tokens = io_detail::split_tokens(in.line(), true);
    if (!tokens.empty()) return tokens;
  }
}

}  // namespace

Mesh read_off(const Bytes& data, const std::string& path) {
  io_detail::ByteCursor in(data, path);
  auto tokens = next_tokens(in);
  if (tokens[0] == "OFF") {
    tokens.erase(tokens.begin());
    if (tokens.empty()) tokens = next_tokens(in);
  } else if (tokens[0].size() > 3 && tokens[0].substr(tokens[0].size() - 3) == "OFF") {
    in.fail("unsupported OFF variant '" + std::string(tokens[0]) + "'");
  }
  if (tokens.size() < 2) in.fail("bad counts line");
  const long long nv = io_detail::parse_int(tokens[0], path);
  const long long nf = io_detail::parse_int(tokens[1], path);
  // Each vertex or face takes at least two bytes, which bounds honest counts by the file size.
  if (nv < 0 || nf < 0 || static_cast<unsigned long long>(nv + nf) > data.size()) in.fail("bad counts");

  Mesh mesh;
  mesh.V.resize(nv, 3);
  for (long long v = 0; v < nv; ++v) {
    const auto t = next_tokens(in);
    if (t.size() < 3) in.fail("vertex line with fewer than 3 coordinates");
    for (int d = 0; d < 3; ++d) mesh.V(v, d) = io_detail::parse_double(t[d], path);
  }
  std::vector<int> corners;
  corners.reserve(3 * static_cast<std::size_t>(nf));
  for (long long f = 0; f < nf; ++f) {
    const auto t = next_tokens(in);
    const long long n = io_detail::parse_int(t[0], path);
    if (n < 3 || static_cast<long long>(t.size()) < n + 1) in.fail("bad face line");
    std::vector<int> polygon(static_cast<std::size_t>(n));
    for (long long c = 0; c < n; ++c) {
      const long long v = io_detail::parse_int(t[c + 1], path);
      if (v < 0 || v >= nv) in.fail("face index out of range");
      polygon[c] = static_cast<int>(v);
    }
    for (long long c = 1; c + 1 < n; ++c) {
      corners.push_back(polygon[0]);
      corners.push_back(polygon[c]);
      corners.push_back(polygon[c + 1]);
    }
  }
  mesh.F = Eigen::Map<const MatX3i>(corners.data(), static_cast<Eigen::Index>(corners.size() / 3), 3);
  io_detail::check_read_mesh(mesh, path);
  return mesh;
}

Bytes write_off(const Mesh& mesh) {
  io_detail::check_write_mesh(mesh, "write_off");
  Bytes out;
  io_detail::append_format(out, "OFF\n%lld %lld 0\n", static_cast<long long>(mesh.V.rows()), static_cast<long long>(mesh.F.rows()));
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
    io_detail::append_format(out, "%.17g %.17g %.17g\n", mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    io_detail::append_format(out, "3 %d %d %d\n", mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
  return out;
}

}  // namespace pm::geo
