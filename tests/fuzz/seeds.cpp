#include "tests/fuzz/seeds.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <vector>

#include "autodiff/param_file.h"
#include "common/file_io.h"
#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "nn/model/model_config.h"

namespace pm::fuzz {

namespace {

namespace fs = std::filesystem;

Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }

template <class T>
void put(Bytes& b, std::size_t offset, T value, bool swap) {
  std::uint8_t raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (swap) std::reverse(raw, raw + sizeof(T));
  std::memcpy(b.data() + offset, raw, sizeof(T));
}

// A 4 x 3 x 2 int16 image with an sform, in either NIfTI version and byte order (nifti1.h and
// nifti2.h field offsets): the writer makes only little-endian NIfTI-1.
Bytes handmade_nifti(int version, bool swap) {
  const bool v2 = version == 2;
  const std::size_t header = v2 ? 540 : 348, offset = header + 4;
  Bytes b(offset, 0);
  put(b, 0, static_cast<std::int32_t>(header), swap);
  const std::int64_t dims[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  const double pixdim[8] = {1, 0.7, 0.7, 5, 1, 1, 1, 1};
  const double srow[12] = {0, 0, 5, -10, 0.7, 0, 0, 20, 0, 0.7, 0, -30};
  if (v2) {
    std::memcpy(b.data() + 4, "n+2\0\r\n\032\n", 8);
    put(b, 12, std::int16_t{4}, swap);
    put(b, 14, std::int16_t{16}, swap);
    for (int d = 0; d < 8; ++d) put(b, 16 + 8 * d, dims[d], swap);
    for (int d = 0; d < 8; ++d) put(b, 104 + 8 * d, pixdim[d], swap);
    put(b, 168, static_cast<std::int64_t>(offset), swap);
    put(b, 176, 1.0, swap);
    put(b, 348, std::int32_t{1}, swap);
    for (int q = 0; q < 12; ++q) put(b, 400 + 8 * q, srow[q], swap);
  } else {
    std::memcpy(b.data() + 344, "n+1\0", 4);
    for (int d = 0; d < 8; ++d) put(b, 40 + 2 * d, static_cast<std::int16_t>(dims[d]), swap);
    put(b, 70, std::int16_t{4}, swap);
    put(b, 72, std::int16_t{16}, swap);
    for (int d = 0; d < 8; ++d) put(b, 76 + 4 * d, static_cast<float>(pixdim[d]), swap);
    put(b, 108, static_cast<float>(offset), swap);
    put(b, 112, 1.0f, swap);
    put(b, 254, std::int16_t{1}, swap);
    for (int q = 0; q < 12; ++q) put(b, 280 + 4 * q, static_cast<float>(srow[q]), swap);
  }
  for (int v = 0; v < 24; ++v) {
    b.resize(b.size() + 2);
    put(b, b.size() - 2, static_cast<std::int16_t>(v % 5 == 0 ? 2 : v % 3), swap);
  }
  return b;
}

class SeedWriter {
public:
  explicit SeedWriter(std::string dir) : dir_(std::move(dir)) {}
  void add(const std::string& target, const Bytes& data) {
    const fs::path folder = fs::path(dir_) / target;
    fs::create_directories(folder);
    char name[32];
    std::snprintf(name, sizeof name, "seed_%02d", count_[target]++);
    write_file_atomic((folder / name).string(), data);
    ++total_;
  }
  // A file written by one of the project's path-based writers, then stored as a seed.
  template <class Write>
  void add_written(const std::string& target, const std::string& extension, Write&& write) {
    const std::string tmp = (fs::path(dir_) / (".scratch" + extension)).string();
    write(tmp);
    add(target, read_file(tmp));
    fs::remove(tmp);
  }
  int total() const { return total_; }

private:
  std::string dir_;
  std::map<std::string, int> count_;
  int total_ = 0;
};

}  // namespace

int write_seeds(const std::string& dir) {
  fs::create_directories(dir);
  SeedWriter seeds(dir);

  // gzip: one member, two members, empty, long runs.
  const Bytes hello = text("pelvimesh gzip seed: bladder uterus rectum\n");
  seeds.add("gzip", gzip(hello));
  Bytes two = gzip(hello);
  const Bytes second = gzip(text("second member"), 9);
  two.insert(two.end(), second.begin(), second.end());
  seeds.add("gzip", two);
  seeds.add("gzip", gzip(Bytes{}));
  seeds.add("gzip", gzip(Bytes(5000, 'a'), 1));

  // NIfTI: the writer's datatypes, plain and gzipped, a float image, both versions and byte orders.
  geo::LabelMap labels({6, 5, 4}, Eigen::Matrix4d::Identity(), 0);
  labels.voxel_to_world.diagonal() << 0.7, 0.7, 5.0, 1.0;
  for (std::size_t v = 0; v < labels.data.size(); ++v) labels.data[v] = v % 7 == 0 ? 1 : v % 11 == 0 ? 3 : 0;
  for (auto type : {geo::LabelDatatype::uint8, geo::LabelDatatype::int16, geo::LabelDatatype::int32})
    for (const char* ext : {".nii", ".nii.gz"})
      seeds.add_written("nifti", ext, [&](const std::string& path) {
        geo::NiftiWriteOptions options;
        options.datatype = type;
        geo::write_label_map(path, labels, options);
      });
  geo::ScalarField field({3, 3, 3}, Eigen::Matrix4d::Identity(), 0.5f);
  seeds.add_written("nifti", ".nii", [&](const std::string& path) { geo::write_scalar_image(path, field); });
  for (int version : {1, 2})
    for (bool swap : {false, true}) seeds.add("nifti", handmade_nifti(version, swap));

  // Meshes: an icosphere through every writer and encoding, and hand-written polygons.
  const geo::Mesh sphere = geo::icosphere(1);
  seeds.add("stl", geo::write_stl(sphere, geo::MeshEncoding::binary));
  seeds.add("stl", geo::write_stl(sphere, geo::MeshEncoding::ascii));
  seeds.add("obj", geo::write_obj(sphere));
  seeds.add("obj", text("# a quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                        "f 1//1 2//1 3//1 4//1\nf -4 -3 -1\n"));
  seeds.add("ply", geo::write_ply(sphere, geo::MeshEncoding::binary));
  seeds.add("ply", geo::write_ply(sphere, geo::MeshEncoding::ascii));
  seeds.add("off", geo::write_off(sphere));
  seeds.add("off", text("OFF\n# quad\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n"));
  seeds.add("vtk", geo::write_vtk(sphere, geo::MeshEncoding::ascii));
  seeds.add("vtk", geo::write_vtk(sphere, geo::MeshEncoding::binary));

  // Parameter files, and a model file's architecture text (as a parameter file and bare).
  ad::Parameter<float> w("layer.weight", ad::Matrix<float>::Constant(3, 2, 0.25f));
  ad::Parameter<float> b("layer.bias", ad::Matrix<float>::Constant(1, 2, -1.0f));
  ad::Parameter<double> d("scale", ad::Matrix<double>::Constant(2, 2, 3.0));
  seeds.add_written("param_file", ".pmp", [&](const std::string& path) {
    ad::save_parameters<float>(path, {&w, &b}, "{\"seed\":1}");
  });
  seeds.add_written("param_file", ".pmp", [&](const std::string& path) { ad::save_parameters<double>(path, {&d}); });
  const std::string config = nn::to_string(nn::ModelConfig{});
  seeds.add_written("model_config", ".pmw", [&](const std::string& path) {
    ad::save_parameters<float>(path, {&w}, config);
  });
  seeds.add("model_config", text(config));

  // JSON as the project writes it (a cohort manifest) and by hand (every kind of value).
  const std::string cohort =
      "{\n  \"labels\": {\"bladder\": 1, \"uterus\": 2},\n  \"cases\": [\n    {\"id\": \"P000\", \"split\": \"train\", "
      "\"files\": {\"labels\": \"labels.nii.gz\", \"bladder\": \"truth.stl\"}},\n    {\"id\": \"P001\", \"split\": "
      "\"val\", \"files\": {\"labels\": \"labels.nii.gz\"}}\n  ]\n}\n";
  seeds.add("json", text(cohort));
  seeds.add("json", text("[null, true, false, -0.5, 1e-300, 12345678901234, \"a\\u00e9\\n\", {\"k\": []}]"));
  // The training set: a manifest CSV and a cohort.json naming the harness's placeholder files.
  seeds.add("training_set", text("mask,label,organ,truth_surface,split\nlabels.nii.gz,1,bladder,truth.stl,train\n\n"
                                 "labels.nii.gz,2,Uterus,,val\nlabels.nii.gz,3,rectum,,test\n"));
  seeds.add("training_set", text("organ,label,mask\nbladder,1,labels.nii.gz\n"));
  seeds.add("training_set", text(cohort));
  return seeds.total();
}

}  // namespace pm::fuzz
