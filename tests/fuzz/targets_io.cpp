// Fuzz targets for the byte readers of common/ and geometry/io/: gzip, NIfTI, the mesh formats.
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "common/file_io.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "tests/fuzz/fuzz_target.h"

namespace {

using pm::Bytes;
using pm::fuzz::require;

// 2 MiB: an input that inflates to the limit stays quick (with 16 MiB, gzip and nifti ran ~270
// inputs/s) and far below libFuzzer's memory limit; the seeds are a few KB.
constexpr std::uint64_t max_inflated = 2 << 20;

Bytes bytes_of(const std::uint8_t* data, std::size_t size) { return Bytes(data, data + size); }

// The mesh invariants every reader promises (mesh_io.h), and an exact round trip through the
// format's writer where the format stores doubles.
using Reader = pm::geo::Mesh (*)(const Bytes&, const std::string&);
bool mesh_target(const std::uint8_t* data, std::size_t size, Reader read, Bytes (*write)(const pm::geo::Mesh&)) {
  pm::geo::Mesh mesh;
  try {
    mesh = read(bytes_of(data, size), "fuzz");
  } catch (const pm::InputError&) {
    return false;
  }
  require(mesh.V.rows() > 0 && mesh.F.rows() > 0, "a mesh read has vertices and faces");
  require(mesh.V.allFinite(), "a mesh read has finite coordinates");
  require(mesh.F.minCoeff() >= 0 && mesh.F.maxCoeff() < mesh.V.rows(), "a mesh read has indices in range");
  if (write) {
    const pm::geo::Mesh again = read(write(mesh), "fuzz-again");
    require(again.V == mesh.V && again.F == mesh.F, "the writer's output reads back to the same mesh");
  }
  return true;
}

}  // namespace

PELVIMESH_FUZZ_TARGET(gzip) {
  const Bytes in = bytes_of(data, size);
  pm::Content c;
  try {
    c = pm::read_content(in, "fuzz", max_inflated);
  } catch (const pm::InputError&) {
    return false;
  }
  require(c.bytes.size() <= max_inflated, "read_content stays within its limit");
  require(c.gzipped == pm::is_gzip(in), "gzip is detected by its magic");
  if (!c.gzipped) {
    require(c.bytes.size() == std::min<std::size_t>(size, max_inflated), "plain content is the bytes themselves");
    require(c.bytes.empty() || std::memcmp(c.bytes.data(), data, c.bytes.size()) == 0,
            "plain content is the bytes themselves");
    return false;  // not gzip
  }
  if (!c.more) require(pm::gunzip(in, "fuzz", max_inflated) == c.bytes, "gunzip agrees with read_content");
  require(pm::gunzip(pm::gzip(c.bytes, 1), "fuzz-again") == c.bytes, "gzip then gunzip is the identity");
  return true;
}

PELVIMESH_FUZZ_TARGET(nifti) {
  const Bytes in = bytes_of(data, size);
  pm::geo::NiftiReadOptions options;
  options.max_bytes = max_inflated;
  bool accepted = false;
  std::optional<std::vector<pm::geo::LabelStat>> stats;
  try {
    pm::geo::NiftiInfo info;
    stats = pm::geo::decode_label_stats(in, "fuzz", &info, options);
    require(info.dim[0] * info.dim[1] * info.dim[2] > 0, "the header's dims are positive");
    accepted = true;
  } catch (const pm::InputError&) {
  }
  try {
    const pm::geo::LabelMap labels = pm::geo::decode_label_map(in, "fuzz", nullptr, options);
    require(labels.data.size() == static_cast<std::size_t>(labels.dims[0]) * labels.dims[1] * labels.dims[2],
            "a label map holds dims voxels");
    require(stats.has_value(), "read_label_stats accepts what read_label_map accepts");
    const auto reference = pm::geo::label_stats(labels);
    require(reference.size() == stats->size(), "read_label_stats counts the labels of read_label_map");
    for (std::size_t k = 0; k < reference.size(); ++k)
      require(reference[k].label == (*stats)[k].label && reference[k].voxels == (*stats)[k].voxels,
              "read_label_stats counts the labels of read_label_map");
    accepted = true;
  } catch (const pm::InputError&) {
  }
  try {
    const pm::geo::ScalarField image = pm::geo::decode_scalar_image(in, "fuzz", options);
    require(image.data.size() == static_cast<std::size_t>(image.dims[0]) * image.dims[1] * image.dims[2],
            "an image holds dims voxels");
    accepted = true;
  } catch (const pm::InputError&) {
  }
  return accepted;
}

PELVIMESH_FUZZ_TARGET(stl) {
  // STL stores floats and welds equal vertices on read, so it round-trips only through floats.
  return mesh_target(data, size, pm::geo::read_stl, nullptr);
}

PELVIMESH_FUZZ_TARGET(obj) { return mesh_target(data, size, pm::geo::read_obj, pm::geo::write_obj); }

PELVIMESH_FUZZ_TARGET(ply) {
  return mesh_target(data, size, pm::geo::read_ply,
                     [](const pm::geo::Mesh& m) { return pm::geo::write_ply(m, pm::geo::MeshEncoding::binary); });
}

PELVIMESH_FUZZ_TARGET(off) { return mesh_target(data, size, pm::geo::read_off, pm::geo::write_off); }

PELVIMESH_FUZZ_TARGET(vtk) {
  return mesh_target(data, size, pm::geo::read_vtk,
                     [](const pm::geo::Mesh& m) { return pm::geo::write_vtk(m, pm::geo::MeshEncoding::ascii); });
}
