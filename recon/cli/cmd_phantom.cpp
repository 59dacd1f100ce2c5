#include <cstdio>

#include "common/parallel.h"
#include "recon/cli/args.h"
#include "recon/cli/outputs.h"
#include "recon/phantom/cohort.h"
#include "recon/phantom/rasterize.h"

namespace pm::cli {

namespace {

phantom::NoiseLevel parse_noise(const std::string& text) {
  if (text == "none") return phantom::NoiseLevel::none;
  if (text == "mild") return phantom::NoiseLevel::mild;
  if (text == "strong") return phantom::NoiseLevel::strong;
  throw UsageError("--noise: expected none, mild or strong, got '" + text + "'");
}

}  // namespace

int run_phantom(int argc, char** argv) {
  return run_guarded("phantom", [&] {
    ArgParser args("phantom",
                   "Generates a synthetic female pelvic cohort: per subject a sagittal MRI label map (.nii.gz),\n"
                   "the true bladder, uterus and rectum surfaces (STL, world mm) and the parameters (JSON), plus\n"
                   "a manifest (cohort.json, cohort.csv) with a 75/5/20 train/val/test split. See docs/phantom.md.");
    const phantom::PhantomOptions defaults;  // the library's (recon/phantom/phantom.h)
    int subjects = 100;                      // the paper's cohort size (75/5/20 cases)
    std::uint64_t seed = 0;
    std::string noise = phantom::noise_name(defaults.noise), out, json_path;
    std::string labels = std::to_string(defaults.labels[0]) + "," + std::to_string(defaults.labels[1]) + "," +
                         std::to_string(defaults.labels[2]);
    double obliquity = defaults.mri.max_obliquity_deg;
    int threads = 0, supersample = defaults.supersample;
    bool force = false;
    args.option("subjects", 'n', "N", "number of subjects", &subjects, Range::between(1, 100000));
    args.option("seed", 0, "S", "random seed: the same seed gives the same bytes", &seed);
    args.option("noise", 0, "LEVEL", "segmentation-like imperfections: none, mild or strong", &noise);
    args.option("labels", 0, "B,U,R", "labels of the bladder, uterus and rectum", &labels);
    args.option("obliquity", 0, "DEG", "largest random tilt of the acquisition (0: axis-aligned)", &obliquity,
                Range::between(0, 15));
    args.option("supersample", 0, "S", "partial-volume samples per voxel axis", &supersample, Range::between(1, 16));
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    args.option("output", 'o', "DIR", "output directory", &out);
    args.flag("force", "overwrite existing outputs", &force);
    args.option("json", 0, "FILE", "also write the manifest (DIR/cohort.json) to FILE", &json_path);
    if (!args.parse(argc, argv, 2)) return 0;
    if (out.empty()) throw UsageError("missing -o DIR (see pelvimesh phantom --help)");

    std::vector<int> ids;
    try {
      ids = phantom::parse_label_list(labels, "--labels");
    } catch (const InputError& e) {
      throw UsageError(e.what());
    }
    if (ids.size() != 3) throw UsageError("--labels: three labels expected (bladder, uterus, rectum)");
    if (ids[0] == ids[1] || ids[0] == ids[2] || ids[1] == ids[2]) throw UsageError("--labels: labels must differ");

    phantom::CohortOptions options;
    options.phantom.labels = {ids[0], ids[1], ids[2]};
    options.subjects = subjects;
    options.seed = seed;
    options.phantom.noise = parse_noise(noise);
    options.phantom.mri.max_obliquity_deg = obliquity;
    options.phantom.supersample = supersample;
    OutputSet outputs(overwrite_if(force));
    outputs.directory(out, "-o");  // first: --json may name a file inside it
    json_output(outputs, json_path, "--json");
    if (stderr_is_terminal())
      options.progress = [](int done, int total) {
        std::fprintf(stderr, "\rphantom: %d/%d subjects", done, total);
        if (done == total) std::fprintf(stderr, "\n");
        std::fflush(stderr);
      };
    ThreadLimit limit(threads);
    const Json manifest = phantom::write_cohort(outputs, out, options);
    write_json(outputs, json_path, manifest);
    outputs.commit();
    return 0;
  });
}

}  // namespace pm::cli
