// Parameter files: named tensors in a versioned little-endian binary with a CRC-32 trailer.
//
//   "PMPARAMS" | u32 version (1) | u32 metadata bytes | metadata (UTF-8, e.g. JSON)
//   | u32 count | count x { u32 name bytes | name | u8 dtype (1 f32, 2 f64) | u64 rows | u64 cols | data }
//   | u32 crc32 of everything before it
//
// Reading checks the size, the checksum, the version and every length before touching data, so
// a truncated, corrupted or foreign file gives a FileError naming the file and the problem.
#pragma once

#include <string>
#include <vector>

#include "autodiff/tape.h"
#include "common/file_io.h"

namespace pm::ad {

struct NamedTensor {
  std::string name;
  Matrix<double> value;  // stored precision is kept in `stored_as_double`
  bool stored_as_double = false;
};

struct ParameterFile {
  std::string metadata;
  std::vector<NamedTensor> tensors;
};

// Writes atomically; names must be unique and non-empty.
template <class T>
void save_parameters(const std::string& path, const std::vector<const Parameter<T>*>& params,
                     const std::string& metadata = "", Overwrite overwrite = Overwrite::allow);

ParameterFile read_parameter_file(const std::string& path);
// The same over a file's bytes already in memory (`path` only names it in errors).
ParameterFile decode_parameter_file(const Bytes& data, const std::string& path);

// Loads values into `params`, which must match the file exactly: same names (any order), same
// shapes, nothing missing and nothing extra. Returns the metadata. On error nothing is modified.
template <class T>
std::string load_parameters(const std::string& path, const std::vector<Parameter<T>*>& params);

}  // namespace pm::ad
