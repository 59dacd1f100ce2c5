#include "recon/phantom/cohort.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "common/error.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"

namespace pm::phantom {

namespace fs = std::filesystem;

const char* split_name(Split split) {
  switch (split) {
    case Split::train: return "train";
    case Split::val: return "val";
    case Split::test: return "test";
  }
  return "?";
}

const char* noise_name(NoiseLevel level) {
  switch (level) {
    case NoiseLevel::none: return "none";
    case NoiseLevel::mild: return "mild";
    case NoiseLevel::strong: return "strong";
  }
  return "?";
}

std::array<int, 3> split_sizes(int n) {
  if (n < 0) throw InputError("split_sizes: n must be >= 0");
  // Integer percentages keep the rounding exact: quota_s = n * pct_s / 100.
  constexpr std::array<int, 3> pct{75, 5, 20};
  std::array<int, 3> size{};
  std::array<int, 3> remainder{};
  int left = n;
  for (int s = 0; s < 3; ++s) {
    size[s] = n * pct[s] / 100;
    remainder[s] = n * pct[s] % 100;
    left -= size[s];
  }
  while (left-- > 0) {
    int best = 0;
    for (int s = 1; s < 3; ++s)
      if (remainder[s] > remainder[best]) best = s;
    ++size[best];
    remainder[best] = -1;
  }
  return size;
}

std::vector<Split> assign_splits(int n, std::uint64_t seed) {
  const std::array<int, 3> size = split_sizes(n);
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  Rng rng = Rng(seed).split(0x53504C4954ULL);  // "SPLIT": a stream no subject uses
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng.below(static_cast<std::uint64_t>(i) + 1)]);
  std::vector<Split> split(n);
  for (int r = 0; r < n; ++r) split[order[r]] = r < size[0] ? Split::train : r < size[0] + size[1] ? Split::val : Split::test;
  return split;
}

std::string subject_id(int index, int n) {
  const int width = std::max(3, static_cast<int>(std::to_string(std::max(n - 1, 0)).size()));
  const std::string digits = std::to_string(index);
  std::string id(1, 'P');
  id.append(static_cast<std::size_t>(std::max(0, width - static_cast<int>(digits.size()))), '0');
  id.append(digits);
  return id;
}

namespace {

Json grid_json(const geo::LabelMap& labels) {
  Json g = Json::object();
  g["dims"] = Json::array({labels.dims[0], labels.dims[1], labels.dims[2]});
  Json rows = Json::array();
  for (int r = 0; r < 4; ++r)
    rows.push_back(Json::array({labels.voxel_to_world(r, 0), labels.voxel_to_world(r, 1), labels.voxel_to_world(r, 2),
                                labels.voxel_to_world(r, 3)}));
  g["voxel_to_world"] = rows;
  g["orientation"] = geo::orientation_code(labels.voxel_to_world);
  return g;
}

std::array<double, 3> label_volumes_ml(const geo::LabelMap& labels, const std::array<int, 3>& ids) {
  std::array<long long, 3> count{};
  for (std::int32_t v : labels.data)
    for (int o = 0; o < 3; ++o) count[o] += v == ids[o];
  std::array<double, 3> ml{};
  for (int o = 0; o < 3; ++o) ml[o] = count[o] * labels.voxel_volume() / 1000.0;
  return ml;
}

Json organ_values(const std::array<double, 3>& v) {
  Json j = Json::object();
  for (Organ o : kOrgans) j[organ_name(o)] = v[int(o)];
  return j;
}

std::string csv_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

}  // namespace

Json write_cohort(const std::string& dir, const CohortOptions& options) {
  OutputSet outputs(options.overwrite);
  Json manifest = write_cohort(outputs, dir, options);
  outputs.commit();
  return manifest;
}

Json write_cohort(OutputSet& outputs, const std::string& dir, const CohortOptions& options,
                  std::vector<Subject>* subjects) {
  const int n = options.subjects;
  if (n < 1) throw InputError("phantom: --subjects must be >= 1");
  const bool noisy = options.phantom.noise != NoiseLevel::none;
  const fs::path root(dir);
  // Every output declared before any work: existing ones are refused now, not half-way.
  outputs.directory(dir, "-o");
  for (int i = 0; i < n; ++i) {
    const fs::path sub = root / subject_id(i, n);
    outputs.directory(sub.string(), "-o");
    outputs.file((sub / "labels.nii.gz").string(), "-o");
    if (noisy) outputs.file((sub / "labels_clean.nii.gz").string(), "-o");
    else outputs.discard((sub / "labels_clean.nii.gz").string(), "-o");  // a noisy run's, now stale
    for (Organ o : kOrgans) outputs.file((sub / (std::string(organ_name(o)) + ".stl")).string(), "-o");
    outputs.file((sub / "params.json").string(), "-o");
  }
  outputs.file((root / "cohort.json").string(), "-o");
  outputs.file((root / "cohort.csv").string(), "-o");

  const std::vector<Split> split = assign_splits(n, options.seed);
  std::vector<Json> cases(n);
  std::vector<std::string> csv_rows(n);
  if (subjects) subjects->assign(n, Subject{});
  std::mutex progress_mutex;
  int done = 0;
  parallel_for(n, 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t i = begin; i < end; ++i) {
      const int index = static_cast<int>(i);
      const std::string id = subject_id(index, n);
      const Subject s = generate_subject(options.seed, index, options.phantom);
      const fs::path sub = root / id;
      Json files = Json::object();
      geo::NiftiWriteOptions nifti;
      nifti.datatype = geo::LabelDatatype::uint8;
      for (int l : options.phantom.labels)
        if (l > 255) nifti.datatype = geo::LabelDatatype::smallest;
      auto write_labels = [&](const std::string& name, const geo::LabelMap& map) {
        outputs.write_with((sub / name).string(), [&](const std::string& tmp) { geo::write_label_map(tmp, map, nifti); });
      };
      write_labels("labels.nii.gz", s.labels);
      files["labels"] = id + "/labels.nii.gz";
      if (noisy) {
        write_labels("labels_clean.nii.gz", s.clean_labels);
        files["labels_clean"] = id + "/labels_clean.nii.gz";
      }
      for (Organ o : kOrgans) {
        const std::string name = std::string(organ_name(o)) + ".stl";
        outputs.write((sub / name).string(), geo::write_stl(s.surfaces[int(o)], geo::MeshEncoding::binary));
        files[organ_name(o)] = id + "/" + name;
      }
      files["params"] = id + "/params.json";
      Json params = subject_json(s);
      params["id"] = id;
      params["split"] = split_name(split[index]);
      params["grid"] = grid_json(s.labels);
      const std::array<double, 3> mask_ml = label_volumes_ml(s.clean_labels, options.phantom.labels);
      params["mask_volume_ml"] = organ_values(mask_ml);
      outputs.write((sub / "params.json").string(), params.dump(2) + "\n");

      Json c = Json::object();
      c["id"] = id;
      c["split"] = split_name(split[index]);
      c["files"] = files;
      c["volume_ml"] = organ_values(s.volume_ml);
      c["mask_volume_ml"] = organ_values(mask_ml);
      c["bladder_filling_ml"] = s.params.bladder.target_volume_ml;
      c["uterus_version_deg"] = s.params.uterus.version_deg;
      c["uterus_flexion_deg"] = s.params.uterus.flexion_deg;
      c["fibroid"] = s.params.uterus.fibroid;
      c["rectum_length_mm"] = s.params.rectum.length_mm;
      c["slices"] = s.labels.dims[2];
      cases[index] = c;
      csv_rows[index] = id + "," + split_name(split[index]) + "," + id + "/labels.nii.gz," + id + "/bladder.stl," + id +
                        "/uterus.stl," + id + "/rectum.stl," + csv_number(s.volume_ml[0]) + "," +
                        csv_number(s.volume_ml[1]) + "," + csv_number(s.volume_ml[2]) + "," +
                        csv_number(s.params.uterus.version_deg) + "," + csv_number(s.params.uterus.flexion_deg) + "," +
                        (s.params.uterus.fibroid ? "1" : "0") + "," + csv_number(s.params.rectum.length_mm) + "\n";
      if (subjects) (*subjects)[index] = s;
      if (options.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        options.progress(++done, n);
      }
    }
  });

  Json manifest = Json::object();
  manifest["generator"] = "pelvimesh phantom";
  manifest["seed"] = static_cast<unsigned long long>(options.seed);
  manifest["subjects"] = n;
  manifest["noise"] = noise_name(options.phantom.noise);
  const std::array<int, 3> sizes = split_sizes(n);
  Json sj = Json::object();
  sj["train"] = sizes[0];
  sj["val"] = sizes[1];
  sj["test"] = sizes[2];
  manifest["split_sizes"] = sj;
  Json labels = Json::object();
  for (Organ o : kOrgans) labels[organ_name(o)] = options.phantom.labels[int(o)];
  manifest["labels"] = labels;
  const SagittalMriOptions& mri = options.phantom.mri;
  Json m = Json::object();
  m["matrix"] = Json::array({mri.matrix_i, mri.matrix_j});
  m["fov_mm"] = mri.fov_mm;
  m["pixel_mm"] = mri.fov_mm / mri.matrix_i;
  m["slice_spacing_mm"] = mri.slice_spacing_mm;
  m["max_obliquity_deg"] = mri.max_obliquity_deg;
  m["supersample"] = options.phantom.supersample;
  manifest["mri"] = m;
  manifest["mesh_spacing_mm"] = options.phantom.mesh_spacing_mm;
  Json list = Json::array();
  for (auto& c : cases) list.push_back(std::move(c));
  manifest["cases"] = list;
  outputs.write((root / "cohort.json").string(), manifest.dump(2) + "\n");
  std::string csv =
      "id,split,labels,bladder_stl,uterus_stl,rectum_stl,bladder_ml,uterus_ml,rectum_ml,uterus_version_deg,"
      "uterus_flexion_deg,fibroid,rectum_length_mm\n";
  for (const auto& row : csv_rows) csv += row;
  outputs.write((root / "cohort.csv").string(), csv);
  return manifest;
}

}  // namespace pm::phantom
