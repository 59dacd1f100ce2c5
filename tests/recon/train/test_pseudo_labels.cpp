#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>

#include "common/file_io.h"
#include "geometry/io/nifti.h"
#include "recon/organ_input.h"
#include "recon/train/pseudo_labels.h"
#include "tests/support/synthetic_set.h"

using namespace pm;
namespace train = pm::recon::train;
namespace fs = std::filesystem;

namespace {

train::PseudoLabelOptions quick_fit(const std::string& cache) {
  train::PseudoLabelOptions o;
  o.fit.iterations = 40;
  o.fit.template_level = 2;
  o.fit.target_points = 800;
  o.fit.objective.mesh_samples = 800;
  o.cache_dir = cache;
  return o;
}

bool same(const geo::MatX3d& a, const geo::MatX3d& b) {
  return a.rows() == b.rows() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

}  // namespace

TEST_CASE("pseudo-labels: the cold fit, cached by key, reused, a damaged file refitted") {
  const test::SyntheticSet s = test::synthetic_set("pseudo", 3, 1);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const std::string cache = (fs::path(s.dir) / "cache").string();
  const train::PseudoLabelOptions options = quick_fit(cache);
  const std::vector<int> cases = {0, 1, 2, 3};
  int progress_calls = 0;
  const train::PseudoLabelRun first =
      train::make_pseudo_labels(set, cases, options, [&](int done, int total, bool) {
        ++progress_calls;
        CHECK(total == 4);
        CHECK(done == progress_calls);
      });
  CHECK(progress_calls == 4);
  CHECK(first.fitted == 4);
  CHECK(first.cached == 0);
  // Exactly fit_template's result with the same options, in the organ input's frame.
  const train::TrainingCase& c = set.cases[1];
  const geo::LabelMap labels = geo::read_label_map(c.mask);
  const recon::OrganInput input = recon::make_organ_input(labels, c.label, c.mask);
  const recon::FitResult fit = recon::fit_template(input.initial.mesh, options.fit, &input.initial.mask);
  CHECK(same(first.labels[1].canonical, fit.canonical.V));
  CHECK(first.labels[1].frame.center == input.frame.center);
  CHECK(first.labels[1].frame.scale == input.frame.scale);
  CHECK(first.labels[1].canonical.rows() == 162);
  // Second run: everything from the cache, the same bytes.
  const train::PseudoLabelRun second = train::make_pseudo_labels(set, cases, options);
  CHECK(second.cached == 4);
  CHECK(second.fitted == 0);
  for (int i = 0; i < 4; ++i) {
    CHECK(same(second.labels[static_cast<std::size_t>(i)].canonical, first.labels[static_cast<std::size_t>(i)].canonical));
    CHECK(second.labels[static_cast<std::size_t>(i)].frame.center == first.labels[static_cast<std::size_t>(i)].frame.center);
    CHECK(second.labels[static_cast<std::size_t>(i)].final_terms.total == first.labels[static_cast<std::size_t>(i)].final_terms.total);
  }
  // A damaged cache file is refitted and replaced.
  const std::string damaged = (fs::path(cache) / (first.labels[2].key + ".pmpl")).string();
  Bytes bytes = read_file(damaged);
  bytes[bytes.size() / 2] ^= 0x40;
  write_file_atomic(damaged, bytes);
  const train::PseudoLabelRun third = train::make_pseudo_labels(set, cases, options);
  CHECK(third.refitted == 1);
  CHECK(third.fitted == 1);
  CHECK(same(third.labels[2].canonical, first.labels[2].canonical));
  CHECK(train::make_pseudo_labels(set, cases, options).cached == 4);
}

TEST_CASE("pseudo-label key: changes with the mask, the label, the fit options and the fit code's fingerprint") {
  const test::SyntheticSet s = test::synthetic_set("keys", 2, 0);
  const train::TrainingSet set = train::read_training_set(s.csv);
  const geo::LabelMap a = geo::read_label_map(set.cases[0].mask);
  geo::LabelMap b = a;
  b.data[b.data.size() / 2] ^= 1;
  const train::PseudoLabelOptions options = quick_fit("");
  const std::string fp = train::fit_fingerprint(options);
  CHECK(fp == train::fit_fingerprint(options));  // deterministic
  const std::string key = train::pseudo_label_key(a, 1, options, fp);
  CHECK(key.size() == 16);
  CHECK(key == train::pseudo_label_key(a, 1, options, fp));
  CHECK(key != train::pseudo_label_key(b, 1, options, fp));
  CHECK(key != train::pseudo_label_key(a, 2, options, fp));
  CHECK(key != train::pseudo_label_key(a, 1, options, "another fit code"));
  train::PseudoLabelOptions other = options;
  other.fit.objective.weights.laplacian = 0.1;
  CHECK(key != train::pseudo_label_key(a, 1, other, fp));
  CHECK(train::fit_fingerprint(other) != fp);  // the fit's arithmetic changed
  other = options;
  other.fit.iterations = 41;
  CHECK(key != train::pseudo_label_key(a, 1, other, fp));
  other = options;
  other.surface.method = recon::SurfaceMethod::marching_cubes;
  CHECK(key != train::pseudo_label_key(a, 1, other, fp));
}
