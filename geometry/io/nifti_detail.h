// What the NIfTI reader (nifti.cpp) and writer (nifti_write.cpp) share; not part of the API.
#pragma once

#include "geometry/io/nifti.h"

namespace pm::geo {

// Bytes of one voxel of a datatype this reader understands; 0 for any other code.
inline int nifti_bytes_per_voxel(int datatype) {
  switch (static_cast<NiftiDatatype>(datatype)) {
    case NiftiDatatype::uint8: case NiftiDatatype::int8: return 1;
    case NiftiDatatype::int16: case NiftiDatatype::uint16: return 2;
    case NiftiDatatype::int32: case NiftiDatatype::uint32: case NiftiDatatype::float32: return 4;
    case NiftiDatatype::int64: case NiftiDatatype::uint64: case NiftiDatatype::float64: return 8;
  }
  return 0;
}

}  // namespace pm::geo
