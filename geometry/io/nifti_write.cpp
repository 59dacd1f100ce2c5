// Writing NIfTI-1 images (nifti.h): little endian, vox_offset 352, sform and qform from the affine.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include <Eigen/Dense>

#include "common/error.h"
#include "common/file_io.h"
#include "geometry/io/nifti.h"
#include "geometry/io/nifti_detail.h"

namespace pm::geo {
namespace {

// Little-endian NIfTI-1 header + 4 zero extension bytes + data.
Bytes encode_nifti1(const std::array<int, 3>& dims, const Eigen::Matrix4d& A, NiftiDatatype datatype,
                    const Bytes& voxel_bytes) {
  Bytes out(352, 0);
  auto put = [&](std::size_t offset, auto value) {
    std::uint8_t raw[sizeof value];
    std::memcpy(raw, &value, sizeof value);
    if constexpr (std::endian::native == std::endian::big) std::reverse(raw, raw + sizeof value);
    std::memcpy(out.data() + offset, raw, sizeof value);
  };
  const Quatern q = affine_to_quatern(A);
  put(0, std::int32_t{348});
  put(40, std::int16_t{3});
  for (int d = 0; d < 3; ++d) put(42 + 2 * d, static_cast<std::int16_t>(dims[d]));
  for (int d = 3; d < 7; ++d) put(42 + 2 * d, std::int16_t{1});
  put(70, static_cast<std::int16_t>(datatype));
  put(72, static_cast<std::int16_t>(8 * nifti_bytes_per_voxel(static_cast<int>(datatype))));
  put(76, static_cast<float>(q.qfac));
  for (int d = 0; d < 3; ++d) put(80 + 4 * d, static_cast<float>(q.pixdim[d]));
  for (int d = 3; d < 7; ++d) put(80 + 4 * d, 1.0f);
  put(108, 352.0f);
  put(112, 1.0f);
  put(123, std::uint8_t{2});  // xyzt_units: mm
  const char descrip[] = "pelvimesh";
  std::memcpy(out.data() + 148, descrip, sizeof descrip);
  put(252, std::int16_t{1});
  put(254, std::int16_t{1});
  for (int d = 0; d < 3; ++d) put(256 + 4 * d, static_cast<float>(q.bcd[d]));
  for (int d = 0; d < 3; ++d) put(268 + 4 * d, static_cast<float>(q.offset[d]));
  for (int row = 0; row < 3; ++row)
    for (int c = 0; c < 4; ++c) put(280 + 16 * row + 4 * c, static_cast<float>(A(row, c)));
  std::memcpy(out.data() + 344, "n+1\0", 4);
  out.insert(out.end(), voxel_bytes.begin(), voxel_bytes.end());
  return out;
}

template <class T>
void check_writable(const Volume<T>& v) {
  for (int d = 0; d < 3; ++d)
    if (v.dims[d] < 1 || v.dims[d] > 32767)
      throw InputError("NIfTI-1 writer: dimension " + std::to_string(v.dims[d]) + " outside 1..32767");
  PELVIMESH_ASSERT(v.data.size() == static_cast<std::size_t>(v.dims[0]) * v.dims[1] * v.dims[2]);
  if (!v.voxel_to_world.allFinite() || !(std::abs(v.voxel_to_world.template topLeftCorner<3, 3>().determinant()) > 1e-12))
    throw InputError("NIfTI writer: singular or non-finite voxel-to-world affine");
}

template <class Out, class T>
void append_little_endian(Bytes& out, const std::vector<T>& values) {
  out.reserve(values.size() * sizeof(Out));
  for (const T value : values) {
    const Out v = static_cast<Out>(value);
    std::uint8_t raw[sizeof(Out)];
    std::memcpy(raw, &v, sizeof(Out));
    if constexpr (std::endian::native == std::endian::big) std::reverse(raw, raw + sizeof(Out));
    out.insert(out.end(), raw, raw + sizeof(Out));
  }
}

void store(const std::string& path, Bytes file, const NiftiWriteOptions& options) {
  if (options.gzip_level < 1 || options.gzip_level > 9) throw InputError("gzip_level: expected 1..9");
  const bool gz = path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  write_file_atomic(path, gz ? gzip(file, options.gzip_level) : file, options.overwrite);
}

}  // namespace

void write_label_map(const std::string& path, const LabelMap& labels, const NiftiWriteOptions& options) {
  check_writable(labels);
  std::int32_t lo = 0, hi = 0;
  if (!labels.data.empty()) {
    const auto [mn, mx] = std::minmax_element(labels.data.begin(), labels.data.end());
    lo = *mn, hi = *mx;
  }
  LabelDatatype type = options.datatype;
  if (type == LabelDatatype::smallest)
    type = lo >= 0 && hi <= 255 ? LabelDatatype::uint8 : lo >= -32768 && hi <= 32767 ? LabelDatatype::int16 : LabelDatatype::int32;
  Bytes data;
  NiftiDatatype code = NiftiDatatype::int32;
  const std::string range = " (labels span " + std::to_string(lo) + ".." + std::to_string(hi) + ")";
  if (type == LabelDatatype::uint8) {
    if (lo < 0 || hi > 255) throw InputError("write_label_map: labels do not fit uint8" + range);
    append_little_endian<std::uint8_t>(data, labels.data);
    code = NiftiDatatype::uint8;
  } else if (type == LabelDatatype::int16) {
    if (lo < -32768 || hi > 32767) throw InputError("write_label_map: labels do not fit int16" + range);
    append_little_endian<std::int16_t>(data, labels.data);
    code = NiftiDatatype::int16;
  } else {
    append_little_endian<std::int32_t>(data, labels.data);
  }
  store(path, encode_nifti1(labels.dims, labels.voxel_to_world, code, data), options);
}

void write_scalar_image(const std::string& path, const ScalarField& image, const NiftiWriteOptions& options) {
  check_writable(image);
  Bytes data;
  append_little_endian<float>(data, image.data);
  store(path, encode_nifti1(image.dims, image.voxel_to_world, NiftiDatatype::float32, data), options);
}

}  // namespace pm::geo
