// NIfTI-1 / NIfTI-2 single-file images (`.nii`, `.nii.gz`) <-> Volume (geometry/image.h).
//
// Reading
//   - gzip is detected by its magic bytes, not by the file name;
//   - either byte order (sizeof_hdr 348 / 540 read both ways; data swapped accordingly);
//   - 3-D images only: dim[0] == 3, or dim[0] >= 4 with every extra dimension equal to 1;
//   - datatypes uint8, int8, int16, uint16, int32, uint32, int64, uint64, float32, float64;
//   - scl_slope / scl_inter applied when slope != 0 and (slope, inter) != (1, 0);
//   - voxel -> world (RAS+ mm, METHOD.md §2): the sform when sform_code > 0, else the qform when
//     qform_code > 0, else diag(pixdim[1..3]) (non-positive pixdims read as 1).
//   Every problem with a file throws pm::FileError(path, one-line problem): not NIfTI, .hdr/.img
//   pairs (unsupported), bad or 4-D dims, 2^31 voxels or more, unsupported datatype, vox_offset
//   past the end, data shorter than the header promises, corrupt gzip, singular affine, a grid
//   whose corners lie beyond +-max_coordinate_mm (1 km, common/limits.h), and (for label maps)
//   non-integral or out-of-int32 values.
//   Bounded memory: the header is read first (at most 540 bytes, inflated when gzipped), and a
//   header that declares more than options.max_bytes (vox_offset + voxels x bytes per voxel,
//   default 1 GiB: common/limits.h) throws LimitError before anything else is read or allocated.
//   Then the file is read and inflated only up to the end of the voxels: bytes past them (trailing
//   data, a gzip bomb's padding) are not read and set NiftiInfo::trailing_data.
//
// Writing: NIfTI-1, little endian, vox_offset 352, sform and qform both set (code 1, scanner) from
//   the volume's affine. The sform is the affine rounded to float; the qform is its closest
//   rotation (polar decomposition) with qfac = -1 for a negative determinant, so it is exact up to
//   float rounding unless the affine has shear. gzip when the path ends in ".gz". Atomic writes.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/file_io.h"
#include "common/limits.h"
#include "geometry/image.h"
#include "geometry/labels.h"

namespace pm::geo {

// NIfTI datatype codes this reader understands.
enum class NiftiDatatype : int {
  uint8 = 2, int16 = 4, int32 = 8, float32 = 16, float64 = 64,
  int8 = 256, uint16 = 512, uint32 = 768, int64 = 1024, uint64 = 1280,
};

enum class AffineSource { sform, qform, pixdim };

// Everything `pelvimesh info` shows; read from the header alone.
struct NiftiInfo {
  int version = 1;                    // 1 or 2
  bool gzipped = false;
  bool byte_swapped = false;          // file byte order differs from little endian
  int ndim = 3;                       // dim[0]
  std::array<std::int64_t, 7> dim{};  // dim[1..7]; entries past ndim are reported as 1
  NiftiDatatype datatype = NiftiDatatype::uint8;
  std::array<double, 8> pixdim{};
  std::int64_t vox_offset = 0;
  double scl_slope = 0.0, scl_inter = 0.0;
  int sform_code = 0, qform_code = 0;
  Eigen::Matrix4d sform = Eigen::Matrix4d::Identity();  // valid when sform_code > 0
  Eigen::Matrix4d qform = Eigen::Matrix4d::Identity();  // valid when qform_code > 0
  Eigen::Matrix4d voxel_to_world = Eigen::Matrix4d::Identity();
  AffineSource affine_source = AffineSource::pixdim;
  std::string orientation;            // e.g. "LAS", see orientation_code
  std::string description;            // the header's descrip field
  bool trailing_data = false;         // the file goes on past the voxels (not read)
};

struct NiftiReadOptions {
  std::uint64_t max_bytes = default_max_image_bytes;  // largest declared size accepted (LimitError beyond)
};

// Header only: the voxels are neither read nor checked (a truncated file passes).
NiftiInfo read_nifti_info(const std::string& path, const NiftiReadOptions& options = {});

// An integer image. Float images are accepted when every (scaled) value is an integer. With
// `info`, also its header (one read of the file instead of two).
LabelMap read_label_map(const std::string& path, NiftiInfo* info = nullptr, const NiftiReadOptions& options = {});

// Any supported datatype, scaled, converted to float.
ScalarField read_scalar_image(const std::string& path, const NiftiReadOptions& options = {});

// label_stats(read_label_map(path)) without building the label map: counted from the stored
// values (a histogram for 1- and 2-byte types; a copy of the values, sorted, when a wider type
// holds more than 4096 distinct ones), so it needs at most the declared size again. nullopt for a
// float image whose values are not all labels (a scalar image); throws where read_label_map does
// otherwise.
std::optional<std::vector<LabelStat>> read_label_stats(const std::string& path, NiftiInfo* info = nullptr,
                                                       const NiftiReadOptions& options = {});

// The same four over a file's bytes already in memory (`path` only names it in errors).
NiftiInfo decode_nifti_info(const Bytes& file, const std::string& path, const NiftiReadOptions& options = {});
LabelMap decode_label_map(const Bytes& file, const std::string& path, NiftiInfo* info = nullptr,
                          const NiftiReadOptions& options = {});
ScalarField decode_scalar_image(const Bytes& file, const std::string& path, const NiftiReadOptions& options = {});
std::optional<std::vector<LabelStat>> decode_label_stats(const Bytes& file, const std::string& path,
                                                         NiftiInfo* info = nullptr, const NiftiReadOptions& options = {});

enum class LabelDatatype { smallest, uint8, int16, int32 };

struct NiftiWriteOptions {
  LabelDatatype datatype = LabelDatatype::smallest;  // smallest of uint8/int16/int32 that fits
  int gzip_level = 6;                                // 1..9, used for ".gz" paths
  Overwrite overwrite = Overwrite::allow;
};

// Throws InputError if a dimension exceeds 32767 (NIfTI-1) or a label does not fit the datatype.
void write_label_map(const std::string& path, const LabelMap& labels, const NiftiWriteOptions& options = {});
// Written as float32; options.datatype is ignored.
void write_scalar_image(const std::string& path, const ScalarField& image, const NiftiWriteOptions& options = {});

// NIfTI quatern_to_mat44: quaternion (b, c, d; a >= 0 implied), offset, voxel sizes (non-positive
// read as 1) and qfac (-1 flips the third axis) -> voxel_to_world.
Eigen::Matrix4d quatern_to_affine(const Eigen::Vector3d& bcd, const Eigen::Vector3d& offset,
                                  const Eigen::Vector3d& pixdim, double qfac);

// The inverse: the rotation closest to the affine's normalised columns. `pixdim` = column norms.
struct Quatern {
  Eigen::Vector3d bcd, offset, pixdim;
  double qfac = 1.0;
};
Quatern affine_to_quatern(const Eigen::Matrix4d& voxel_to_world);

// Anatomical direction (in world RAS+) of increasing i, j, k: three letters from R/L, A/P, S/I,
// each world axis used once (greedy on the largest |direction cosine|). E.g. "LAS", "RAS", "LPS".
std::string orientation_code(const Eigen::Matrix4d& voxel_to_world);

}  // namespace pm::geo
