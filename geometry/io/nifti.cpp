#include "geometry/io/nifti.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include <Eigen/Dense>

#include "common/error.h"
#include "common/limits.h"
#include "common/memory.h"
#include "geometry/io/nifti_detail.h"
#include "geometry/labels.h"

namespace pm::geo {
namespace {

constexpr std::int64_t max_voxels = (std::int64_t{1} << 31) - 1;  // Volume indexes axes with int

// Field offsets of the two header layouts (nifti1.h / nifti2.h).
struct Layout {
  int size, datatype, dim, pixdim, vox_offset, scl_slope, scl_inter, descrip, qform_code, sform_code,
      quatern, srow, magic;
  bool wide;  // NIfTI-2: int64 dims, double floats, int32 codes
};
constexpr Layout nifti1{348, 70, 40, 76, 108, 112, 116, 148, 252, 254, 256, 280, 344, false};
constexpr Layout nifti2{540, 12, 16, 104, 168, 176, 184, 240, 344, 348, 352, 400, 4, true};

// Reads fixed-size fields of a byte buffer in the file's byte order; callers check the size.
class FieldReader {
public:
  FieldReader(const Bytes& bytes, bool swap) : bytes_(bytes), swap_(swap) {}
  template <class T>
  T get(std::size_t offset) const {
    PELVIMESH_ASSERT(offset + sizeof(T) <= bytes_.size());
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, bytes_.data() + offset, sizeof(T));
    if (swap_) std::reverse(raw, raw + sizeof(T));
    T value;
    std::memcpy(&value, raw, sizeof(T));
    return value;
  }

private:
  const Bytes& bytes_;
  bool swap_;
};


std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

struct Parsed {
  NiftiInfo info;
  Bytes bytes;  // the (inflated) file up to the end of the voxels
  std::array<int, 3> dims{};
};

// Reads the first `limit` bytes of the content (common/file_io.h read_content).
using Loader = std::function<Content(std::uint64_t limit)>;

// The header from at most the first 540 bytes, then the file up to the end of the voxels only:
// a file that goes on (trailing data, a gzip bomb) costs the declared size, no more.
Parsed parse(const Loader& load, const std::string& path, const NiftiReadOptions& options, bool header_only) {
  Parsed p;
  Content head = load(nifti2.size);
  p.info.gzipped = head.gzipped;
  p.bytes = std::move(head.bytes);
  const Bytes& b = p.bytes;
  NiftiInfo& info = p.info;
  if (b.size() < 4) throw FileError(path, "too short for a NIfTI header (" + std::to_string(b.size()) + " bytes)");
  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, b.data(), 4);
  const Layout* layout = nullptr;
  for (bool swap : {false, true}) {
    const auto s = FieldReader(b, swap).get<std::int32_t>(0);
    if (s == 348 || s == 540) {
      layout = s == 348 ? &nifti1 : &nifti2;
      info.byte_swapped = swap;
    }
  }
  if (!layout) throw FileError(path, "not a NIfTI file (sizeof_hdr is " + std::to_string(sizeof_hdr) + ", expected 348 or 540)");
  const Layout& L = *layout;
  info.version = L.wide ? 2 : 1;
  if (b.size() < static_cast<std::size_t>(L.size))
    throw FileError(path, "truncated NIfTI-" + std::to_string(info.version) + " header (" + std::to_string(b.size()) + " bytes)");
  const FieldReader r(b, info.byte_swapped);

  const char* magic = reinterpret_cast<const char*>(b.data() + L.magic);
  const char single = L.wide ? '2' : '1';
  if (magic[0] == 'n' && magic[1] == 'i' && magic[2] == single && magic[3] == '\0')
    throw FileError(path, "a .hdr/.img pair header; only single-file .nii images are supported");
  if (!(magic[0] == 'n' && magic[1] == '+' && magic[2] == single && magic[3] == '\0'))
    throw FileError(path, std::string("bad NIfTI-") + single + " magic, expected \"n+" + single + "\"");

  auto real = [&](int offset, int index) {
    return L.wide ? r.get<double>(offset + 8 * index) : double{r.get<float>(offset + 4 * index)};
  };
  auto code = [&](int offset) { return L.wide ? r.get<std::int32_t>(offset) : int{r.get<std::int16_t>(offset)}; };

  // Dimensions.
  std::array<std::int64_t, 8> dim{};
  for (int d = 0; d < 8; ++d) dim[d] = L.wide ? r.get<std::int64_t>(L.dim + 8 * d) : r.get<std::int16_t>(L.dim + 2 * d);
  if (dim[0] < 1 || dim[0] > 7) throw FileError(path, "dim[0] is " + std::to_string(dim[0]) + ", expected 1..7");
  info.ndim = static_cast<int>(dim[0]);
  for (int d = 1; d <= 7; ++d) {
    if (d <= info.ndim && dim[d] <= 0)
      throw FileError(path, "dim[" + std::to_string(d) + "] is " + std::to_string(dim[d]) + ", expected >= 1");
    info.dim[d - 1] = d <= info.ndim ? dim[d] : 1;
  }
  if (info.ndim < 3) throw FileError(path, std::to_string(info.ndim) + "-D image, expected 3-D");
  for (int d = 4; d <= 7; ++d)
    if (info.dim[d - 1] > 1) throw FileError(path, std::to_string(d) + "-D image, expected 3-D");
  std::int64_t voxels = 1;
  for (int d = 0; d < 3; ++d) {
    // Both factors are <= 2^31 - 1 when multiplied, so the int64 product cannot overflow.
    const bool too_large = info.dim[d] > max_voxels || (voxels *= info.dim[d]) > max_voxels;
    if (too_large)
      throw FileError(path, "image too large (" + std::to_string(info.dim[0]) + " x " + std::to_string(info.dim[1]) +
                                " x " + std::to_string(info.dim[2]) + " voxels, limit 2^31 - 1)");
  }
  for (int d = 0; d < 3; ++d) p.dims[d] = static_cast<int>(info.dim[d]);

  const int datatype = r.get<std::int16_t>(L.datatype);  // int16 in both versions
  const int voxel_bytes = nifti_bytes_per_voxel(datatype);
  if (voxel_bytes == 0) throw FileError(path, "unknown/unsupported datatype " + std::to_string(datatype));
  info.datatype = static_cast<NiftiDatatype>(datatype);

  for (int d = 0; d < 8; ++d) info.pixdim[d] = real(L.pixdim, d);
  const double vox_offset = L.wide ? static_cast<double>(r.get<std::int64_t>(L.vox_offset)) : real(L.vox_offset, 0);
  if (!std::isfinite(vox_offset) || vox_offset != std::floor(vox_offset) || vox_offset < L.size)
    throw FileError(path, "vox_offset " + number(vox_offset) + " is not an offset past the " + std::to_string(L.size) + "-byte header");
  if (vox_offset > 1e15) throw FileError(path, "vox_offset " + number(vox_offset) + " is past any plausible end of file");
  info.vox_offset = static_cast<std::int64_t>(vox_offset);
  const std::uint64_t needed = static_cast<std::uint64_t>(info.vox_offset) + static_cast<std::uint64_t>(voxels) * voxel_bytes;
  check_limit(static_cast<double>(needed) / (1 << 20), static_cast<double>(options.max_bytes) / (1 << 20),
              limit_image_mb, path + ": the header declares", "MiB",
              " (vox_offset " + std::to_string(info.vox_offset) + " + " + std::to_string(info.dim[0]) + " x " +
                  std::to_string(info.dim[1]) + " x " + std::to_string(info.dim[2]) + " voxels of " +
                  std::to_string(voxel_bytes) + (voxel_bytes == 1 ? " byte)" : " bytes)"));

  info.scl_slope = real(L.scl_slope, 0);
  info.scl_inter = real(L.scl_inter, 0);
  const char* descrip = reinterpret_cast<const char*>(b.data() + L.descrip);
  info.description.assign(descrip, std::find(descrip, descrip + 80, '\0'));

  // Affines (METHOD.md §2).
  info.qform_code = code(L.qform_code);
  info.sform_code = code(L.sform_code);
  if (info.sform_code > 0) {
    info.sform = Eigen::Matrix4d::Identity();
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 4; ++c) info.sform(row, c) = real(L.srow, 4 * row + c);
  }
  if (info.qform_code > 0) {
    const Eigen::Vector3d bcd(real(L.quatern, 0), real(L.quatern, 1), real(L.quatern, 2));
    const Eigen::Vector3d offset(real(L.quatern, 3), real(L.quatern, 4), real(L.quatern, 5));
    const Eigen::Vector3d zooms(info.pixdim[1], info.pixdim[2], info.pixdim[3]);
    info.qform = quatern_to_affine(bcd, offset, zooms, info.pixdim[0] < 0 ? -1.0 : 1.0);
  }
  if (info.sform_code > 0) {
    info.voxel_to_world = info.sform;
    info.affine_source = AffineSource::sform;
  } else if (info.qform_code > 0) {
    info.voxel_to_world = info.qform;
    info.affine_source = AffineSource::qform;
  } else {
    info.voxel_to_world = Eigen::Matrix4d::Identity();
    for (int d = 0; d < 3; ++d) {
      const double z = info.pixdim[d + 1];
      info.voxel_to_world(d, d) = std::isfinite(z) && z > 0 ? z : 1.0;
    }
    info.affine_source = AffineSource::pixdim;
  }
  const Eigen::Matrix4d& A = info.voxel_to_world;
  const double det = A.topLeftCorner<3, 3>().determinant();
  if (!A.allFinite() || !(std::abs(det) > 1e-12))
    throw FileError(path, "singular or non-finite voxel-to-world affine");
  // Its grid in mm, as a body is (common/limits.h): the corner farthest from the origin.
  double farthest = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector4d ijk(0, 0, 0, 1);
    for (int d = 0; d < 3; ++d)
      if (corner & (1 << d)) ijk(d) = static_cast<double>(info.dim[static_cast<std::size_t>(d)] - 1);
    farthest = std::max(farthest, (A * ijk).head<3>().cwiseAbs().maxCoeff());
  }
  if (!(farthest <= max_coordinate_mm))
    throw FileError(path, "the voxel-to-world affine puts the grid's corners up to " + number(farthest) +
                              " mm from the origin, beyond the +-" + number(max_coordinate_mm) + " mm of a body in mm");
  info.orientation = orientation_code(A);
  if (header_only) return p;

  Content all = load(needed);
  p.bytes = std::move(all.bytes);
  info.trailing_data = all.more;
  if (p.bytes.size() < static_cast<std::uint64_t>(info.vox_offset))
    throw FileError(path, "vox_offset " + number(vox_offset) + " is past the end of the data (" +
                              std::to_string(p.bytes.size()) + " bytes)");
  if (p.bytes.size() < needed)
    throw FileError(path, "data too short: " + std::to_string(p.bytes.size()) + " bytes, the header needs " +
                              std::to_string(needed));
  return p;
}

// Whether the header's scl_slope / scl_inter change the stored values.
bool is_scaled(const NiftiInfo& info) {
  return info.scl_slope != 0.0 && std::isfinite(info.scl_slope) && std::isfinite(info.scl_inter) &&
         !(info.scl_slope == 1.0 && info.scl_inter == 0.0);
}

// An integer in the int32 range (false for NaN and infinities too).
bool is_label(double value) {
  return value == std::floor(value) && value >= std::numeric_limits<std::int32_t>::min() &&
         value <= std::numeric_limits<std::int32_t>::max();
}

// Calls fn(index, value) for every voxel stored as T, byte-swapped to the machine's order.
template <class T, class Fn>
void for_each_stored(const Parsed& p, Fn&& fn) {
  const std::size_t n = static_cast<std::size_t>(p.dims[0]) * p.dims[1] * p.dims[2];
  const std::size_t base = static_cast<std::size_t>(p.info.vox_offset);
  PELVIMESH_ASSERT(base + n * sizeof(T) <= p.bytes.size());  // checked by parse()
  const std::uint8_t* src = p.bytes.data() + base;
  const bool swap = p.info.byte_swapped;
  for (std::size_t v = 0; v < n; ++v, src += sizeof(T)) {
    std::uint8_t bytes[sizeof(T)];
    std::memcpy(bytes, src, sizeof(T));
    if (swap) std::reverse(bytes, bytes + sizeof(T));
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    fn(v, value);
  }
}

// Calls fn(index, value as double) for every voxel, swapped and scaled.
template <class Fn>
void for_each_value(const Parsed& p, Fn&& fn) {
  const NiftiInfo& info = p.info;
  const bool scaled = is_scaled(info);
  auto run = [&](auto tag) {
    for_each_stored<decltype(tag)>(p, [&](std::size_t v, auto value) {
      const double raw = static_cast<double>(value);
      fn(v, scaled ? info.scl_slope * raw + info.scl_inter : raw);
    });
  };
  switch (info.datatype) {
    case NiftiDatatype::uint8: run(std::uint8_t{}); break;
    case NiftiDatatype::int8: run(std::int8_t{}); break;
    case NiftiDatatype::int16: run(std::int16_t{}); break;
    case NiftiDatatype::uint16: run(std::uint16_t{}); break;
    case NiftiDatatype::int32: run(std::int32_t{}); break;
    case NiftiDatatype::uint32: run(std::uint32_t{}); break;
    case NiftiDatatype::int64: run(std::int64_t{}); break;
    case NiftiDatatype::uint64: run(std::uint64_t{}); break;
    case NiftiDatatype::float32: run(float{}); break;
    case NiftiDatatype::float64: run(double{}); break;
  }
}

}  // namespace

namespace {

Loader file_loader(const std::string& path) {
  return [path](std::uint64_t limit) { return read_content(path, limit); };
}

Loader memory_loader(const Bytes& data, const std::string& path) {
  return [&data, path](std::uint64_t limit) { return read_content(data, path, limit); };
}

// Unscaled integers of at most 32 bits are labels as they are: converted without checks.
template <class T>
void convert_integers(const Parsed& p, std::vector<std::int32_t>& out) {
  for_each_stored<T>(p, [&](std::size_t v, T value) { out[v] = static_cast<std::int32_t>(value); });
}

LabelMap to_label_map(const Parsed& p, const std::string& path) {
  LabelMap out;
  out.dims = p.dims;
  out.voxel_to_world = p.info.voxel_to_world;
  const std::size_t n = static_cast<std::size_t>(p.dims[0]) * p.dims[1] * p.dims[2];
  try {
    out.data.reserve(n);
  } catch (const std::bad_alloc&) {
    throw FileError(path, "out of memory allocating the label map (" + std::to_string(n * sizeof(std::int32_t) >> 20) +
                              " MiB for " + std::to_string(n) + " voxels)");
  }
  advise_huge_pages(out.data.data(), n * sizeof(std::int32_t));
  out.data.resize(n);
  // The first offending value is remembered; its message is built once, after the loop.
  double bad_value = 0.0;
  bool non_integral = false, out_of_range = false;
  const bool direct = !is_scaled(p.info);
  switch (direct ? p.info.datatype : NiftiDatatype::float64) {
    case NiftiDatatype::uint8: convert_integers<std::uint8_t>(p, out.data); break;
    case NiftiDatatype::int8: convert_integers<std::int8_t>(p, out.data); break;
    case NiftiDatatype::int16: convert_integers<std::int16_t>(p, out.data); break;
    case NiftiDatatype::uint16: convert_integers<std::uint16_t>(p, out.data); break;
    case NiftiDatatype::int32: convert_integers<std::int32_t>(p, out.data); break;
    default:  // wider integers, floats, scaled values: each checked
      for_each_value(p, [&](std::size_t v, double value) {
        if (is_label(value)) {
          out.data[v] = static_cast<std::int32_t>(value);
        } else if (!non_integral && !out_of_range) {
          bad_value = value;
          (value == std::floor(value) ? out_of_range : non_integral) = true;
        }
      });
  }
  if (non_integral) throw FileError(path, "not a label map (value " + number(bad_value) + " is not an integer)");
  if (out_of_range) throw FileError(path, "label " + number(bad_value) + " outside the int32 range");
  return out;
}

ScalarField to_scalar_image(const Parsed& p, const std::string& path) {
  const std::size_t n = static_cast<std::size_t>(p.dims[0]) * p.dims[1] * p.dims[2];
  ScalarField out;
  try {
    out = ScalarField(p.dims, p.info.voxel_to_world);
  } catch (const std::bad_alloc&) {
    throw FileError(path, "out of memory allocating the image (" + std::to_string(n * sizeof(float) >> 20) + " MiB for " +
                              std::to_string(n) + " voxels)");
  }
  constexpr double float_max = std::numeric_limits<float>::max();
  for_each_value(p, [&](std::size_t v, double value) {
    // Out-of-range double -> float conversion is undefined behaviour; saturate to +-infinity.
    constexpr float inf = std::numeric_limits<float>::infinity();
    out.data[v] = std::abs(value) <= float_max || std::isnan(value) ? static_cast<float>(value) : value > 0 ? inf : -inf;
  });
  return out;
}

// Distinct stored values and their counts, in increasing order (the values of a label map are
// few): 1- and 2-byte types by a histogram; wider ones by counting runs into a small map, and
// when more than 4096 distinct values show up by sorting a copy of the values (at most the
// size of the data again). Returns false at the first value that is not a label (after scaling).
template <class T>
bool count_stored(const Parsed& p, std::map<double, std::int64_t>& out) {
  const NiftiInfo& info = p.info;
  const bool scaled = is_scaled(info);
  auto value_of = [&](T raw) { return scaled ? info.scl_slope * static_cast<double>(raw) + info.scl_inter : static_cast<double>(raw); };
  if constexpr (sizeof(T) <= 2) {
    std::vector<std::int64_t> histogram(std::size_t{1} << (8 * sizeof(T)), 0);
    using U = std::make_unsigned_t<T>;
    for_each_stored<T>(p, [&](std::size_t, T raw) { ++histogram[static_cast<U>(raw)]; });
    for (std::size_t u = 0; u < histogram.size(); ++u) {
      if (histogram[u] == 0) continue;
      const double value = value_of(static_cast<T>(static_cast<U>(u)));
      if (!is_label(value)) return false;
      out[value] += histogram[u];
    }
    return true;
  } else {
    std::map<T, std::int64_t> runs;
    bool ok = true, overflow = false;
    T run_value{};
    std::int64_t run_length = 0;
    for_each_stored<T>(p, [&](std::size_t, T raw) {
      if (!ok || overflow) return;
      if (run_length > 0 && raw == run_value) {
        ++run_length;
        return;
      }
      if (!is_label(value_of(raw))) {
        ok = false;
        return;
      }
      if (run_length > 0) runs[run_value] += run_length;
      run_value = raw, run_length = 1;
      overflow = runs.size() > 4096;
    });
    if (!ok) return false;
    if (!overflow) {
      if (run_length > 0) runs[run_value] += run_length;
      for (const auto& [raw, count] : runs) out[value_of(raw)] += count;
      return true;
    }
    std::vector<T> values;
    values.reserve(static_cast<std::size_t>(p.dims[0]) * p.dims[1] * p.dims[2]);
    bool labels = true;
    for_each_stored<T>(p, [&](std::size_t, T raw) {
      labels = labels && is_label(value_of(raw));  // also rules out NaN before the sort
      values.push_back(raw);
    });
    if (!labels) return false;
    std::sort(values.begin(), values.end());
    for (std::size_t v = 0; v < values.size();) {
      std::size_t end = v + 1;
      while (end < values.size() && values[end] == values[v]) ++end;
      out[value_of(values[v])] += static_cast<std::int64_t>(end - v);
      v = end;
    }
    return true;
  }
}

std::optional<std::vector<LabelStat>> to_label_stats(const Parsed& p, const std::string& path) {
  std::map<double, std::int64_t> counts;
  bool labels = false;
  switch (p.info.datatype) {
    case NiftiDatatype::uint8: labels = count_stored<std::uint8_t>(p, counts); break;
    case NiftiDatatype::int8: labels = count_stored<std::int8_t>(p, counts); break;
    case NiftiDatatype::int16: labels = count_stored<std::int16_t>(p, counts); break;
    case NiftiDatatype::uint16: labels = count_stored<std::uint16_t>(p, counts); break;
    case NiftiDatatype::int32: labels = count_stored<std::int32_t>(p, counts); break;
    case NiftiDatatype::uint32: labels = count_stored<std::uint32_t>(p, counts); break;
    case NiftiDatatype::int64: labels = count_stored<std::int64_t>(p, counts); break;
    case NiftiDatatype::uint64: labels = count_stored<std::uint64_t>(p, counts); break;
    case NiftiDatatype::float32: labels = count_stored<float>(p, counts); break;
    case NiftiDatatype::float64: labels = count_stored<double>(p, counts); break;
  }
  if (!labels) {
    // Integer files with values outside int32 fail as read_label_map does; float ones are images.
    if (p.info.datatype == NiftiDatatype::float32 || p.info.datatype == NiftiDatatype::float64) return std::nullopt;
    to_label_map(p, path);  // throws the reader's message
    throw InternalError("read_label_stats: values that are not labels were accepted");
  }
  const double voxel_ml = std::abs(p.info.voxel_to_world.topLeftCorner<3, 3>().determinant()) / 1000.0;
  std::vector<LabelStat> stats;
  for (const auto& [value, voxels] : counts)
    if (value != 0) stats.push_back({static_cast<std::int32_t>(value), voxels, static_cast<double>(voxels) * voxel_ml});
  return stats;
}

}  // namespace

NiftiInfo read_nifti_info(const std::string& path, const NiftiReadOptions& options) {
  return parse(file_loader(path), path, options, true).info;
}

LabelMap read_label_map(const std::string& path, NiftiInfo* info, const NiftiReadOptions& options) {
  const Parsed p = parse(file_loader(path), path, options, false);
  LabelMap out = to_label_map(p, path);
  if (info) *info = p.info;
  return out;
}

ScalarField read_scalar_image(const std::string& path, const NiftiReadOptions& options) {
  return to_scalar_image(parse(file_loader(path), path, options, false), path);
}

std::optional<std::vector<LabelStat>> read_label_stats(const std::string& path, NiftiInfo* info,
                                                       const NiftiReadOptions& options) {
  const Parsed p = parse(file_loader(path), path, options, false);
  if (info) *info = p.info;
  return to_label_stats(p, path);
}

NiftiInfo decode_nifti_info(const Bytes& file, const std::string& path, const NiftiReadOptions& options) {
  return parse(memory_loader(file, path), path, options, true).info;
}

LabelMap decode_label_map(const Bytes& file, const std::string& path, NiftiInfo* info, const NiftiReadOptions& options) {
  const Parsed p = parse(memory_loader(file, path), path, options, false);
  LabelMap out = to_label_map(p, path);
  if (info) *info = p.info;
  return out;
}

ScalarField decode_scalar_image(const Bytes& file, const std::string& path, const NiftiReadOptions& options) {
  return to_scalar_image(parse(memory_loader(file, path), path, options, false), path);
}

std::optional<std::vector<LabelStat>> decode_label_stats(const Bytes& file, const std::string& path, NiftiInfo* info,
                                                         const NiftiReadOptions& options) {
  const Parsed p = parse(memory_loader(file, path), path, options, false);
  if (info) *info = p.info;
  return to_label_stats(p, path);
}

}  // namespace pm::geo
