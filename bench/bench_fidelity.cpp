// Fidelity of the reconstructions against the true surfaces (issue: the shared objective,
// "Fidelity"): the three real atlas meshes and phantom test subjects, rasterised as sagittal
// MRI label maps (5 mm slices, 0.7 mm in-plane, partial volume), reconstructed by marching cubes
// (+ each classic smoother), slice interpolation and the cold-start fit in its variants; each
// judged by mean symmetric point-to-surface distance and HD95 to the true mesh (mm) and by native
// DSC against the mask. Prints one markdown table per case group.
//
// Usage: bench_fidelity SHARED_DATA_DIR [--subjects N] [--iterations K] [--methods a,b,...]
//   SHARED_DATA_DIR  holds real/meshes/hra_*.stl
//   --subjects N     phantom test subjects (default 10; 0: real meshes only)
//   --methods        subset of the method names below (default: all)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <algorithm>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/io/mesh_io.h"
#include "geometry/mesh_checks.h"
#include "geometry/metrics.h"
#include "geometry/smoothing.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/organ_summary.h"
#include "recon/phantom/cohort.h"
#include "recon/phantom/phantom.h"
#include "recon/phantom/rasterize.h"

namespace {

using namespace pm;

struct Case {
  std::string group;  // "real", "phantom bladder", ...
  std::string name;
  geo::Mesh truth;
  geo::LabelMap labels;
  int label = 1;
};

struct Method {
  std::string name;
  std::function<geo::Mesh(const Case&, const recon::InitialSurface& mc, const recon::InitialSurface& interpolated)> run;
};

struct Score {
  double mean = 0, hd95 = 0, dsc = 0, seconds = 0;
  bool fe_ready = false;
};

recon::FitOptions fit_options(int iterations) {
  recon::FitOptions o;
  o.iterations = iterations;
  return o;
}

std::vector<Method> methods(int iterations) {
  std::vector<Method> m;
  auto smoothed = [](geo::Smoother s) {
    return [s](const Case&, const recon::InitialSurface& mc, const recon::InitialSurface&) { return geo::smooth(mc.mesh, s); };
  };
  auto fitted = [iterations](auto configure, bool interpolated_target) {
    return [=](const Case&, const recon::InitialSurface& mc, const recon::InitialSurface& interpolated) {
      recon::FitOptions o = fit_options(iterations);
      configure(o);
      static_assert(recon::default_fit_target == recon::SurfaceMethod::slice_interpolation);
      return recon::fit_template(interpolated_target ? interpolated.mesh : mc.mesh, o).mesh;
    };
  };
  m.push_back({"mc", smoothed(geo::Smoother::none)});
  m.push_back({"mc+laplacian", smoothed(geo::Smoother::laplacian)});
  m.push_back({"mc+taubin", smoothed(geo::Smoother::taubin)});
  m.push_back({"mc+hc", smoothed(geo::Smoother::hc)});
  m.push_back({"interpolated", [](const Case&, const recon::InitialSurface&, const recon::InitialSurface& i) { return i.mesh; }});
  auto paper = [](recon::FitOptions& o) {  // the paper's objective from the unit sphere, no repairs
    o.objective.weights.laplacian = 0.1;
    o.start_shape = recon::FitStart::sphere;
    o.coarse_levels = 0;
    o.untangle = false;
  };
  auto sphere = [](recon::FitOptions& o) {
    o.start_shape = recon::FitStart::sphere;
    o.coarse_levels = 0;
  };
  m.push_back({"fit paper (mc target)", fitted(paper, false)});
  m.push_back({"fit sphere (mc target)", fitted(sphere, false)});
  m.push_back({"fit default (mc target)", fitted([](recon::FitOptions&) {}, false)});
  m.push_back({"fit sphere", fitted(sphere, true)});
  m.push_back({"fit default", fitted([](recon::FitOptions&) {}, true)});
  return m;
}

std::vector<Case> real_cases(const std::string& shared) {
  std::vector<Case> cases;
  for (const std::string name : {"hra_male_bladder", "hra_female_uterus", "hra_male_rectum"}) {
    Case c{"real", name, geo::read_mesh(shared + "/real/meshes/" + name + ".stl"), {}, 1};
    Rng rng(0);
    const phantom::ImageGrid grid = phantom::sagittal_mri_grid({&c.truth}, {}, rng);
    c.labels = phantom::rasterize({&c.truth}, {1}, grid);
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<Case> phantom_cases(int subjects) {
  std::vector<Case> cases;
  const int cohort = 50;  // the test split of a 50-subject cohort (seed 0): 10 subjects
  const std::vector<phantom::Split> split = phantom::assign_splits(cohort, 0);
  phantom::PhantomOptions options;
  for (int i = 0; i < cohort && static_cast<int>(cases.size()) < 3 * subjects; ++i) {
    if (split[static_cast<std::size_t>(i)] != phantom::Split::test) continue;
    const phantom::Subject s = phantom::generate_subject(0, i, options);
    for (phantom::Organ organ : phantom::kOrgans) {
      const int o = static_cast<int>(organ);
      cases.push_back({std::string("phantom ") + phantom::organ_name(organ), phantom::subject_id(i, cohort),
                       s.surfaces[static_cast<std::size_t>(o)], s.labels, options.labels[static_cast<std::size_t>(o)]});
    }
  }
  return cases;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_fidelity SHARED_DATA_DIR [--subjects N] [--iterations K] [--methods a,b]\n");
    return 2;
  }
  const std::string shared = argv[1];
  int subjects = 10, iterations = 1000;
  std::vector<std::string> only;
  for (int a = 2; a + 1 < argc; a += 2) {
    const std::string flag = argv[a];
    if (flag == "--subjects") subjects = std::atoi(argv[a + 1]);
    else if (flag == "--iterations") iterations = std::atoi(argv[a + 1]);
    else if (flag == "--methods") {
      std::stringstream list(argv[a + 1]);
      for (std::string item; std::getline(list, item, ',');) only.push_back(item);
    } else {
      std::fprintf(stderr, "bench_fidelity: unknown option %s\n", flag.c_str());
      return 2;
    }
  }
  std::vector<Method> all = methods(iterations);
  std::vector<Method> chosen;
  for (const Method& m : all)
    if (only.empty() || std::find(only.begin(), only.end(), m.name) != only.end()) chosen.push_back(m);

  std::vector<Case> cases = real_cases(shared);
  for (Case& c : phantom_cases(subjects)) cases.push_back(std::move(c));

  // scores[group][method] over the cases of the group; real cases are also printed one by one.
  std::map<std::string, std::map<std::string, std::vector<Score>>> scores;
  std::vector<std::string> groups;
  for (const Case& c : cases) {
    if (std::find(groups.begin(), groups.end(), c.group) == groups.end()) groups.push_back(c.group);
    recon::InitialSurfaceOptions mc_options, interpolated_options;
    interpolated_options.method = recon::SurfaceMethod::slice_interpolation;
    const recon::InitialSurface mc = recon::initial_surface(c.labels, {c.label}, c.name, mc_options);
    const recon::InitialSurface interpolated = recon::initial_surface(c.labels, {c.label}, c.name, interpolated_options);
    for (const Method& m : chosen) {
      const auto t0 = std::chrono::steady_clock::now();
      const geo::Mesh mesh = m.run(c, mc, interpolated);
      Score s;
      s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      Rng rng(1);
      const geo::SurfaceDistances d = geo::surface_distances(mesh, c.truth, 20000, rng);
      const recon::SurfaceFacts facts = recon::surface_facts(mesh, mc.mask);
      s.mean = d.mean_symmetric;
      s.hd95 = d.hd95;
      s.dsc = facts.native_dsc;
      s.fe_ready = facts.report.fe_ready();
      scores[c.group][m.name].push_back(s);
      std::fprintf(stderr, "%-16s %-8s %-36s mean %.3f mm  hd95 %.3f mm  DSC %.4f  %s  %.2f s\n", c.group.c_str(),
                   c.name.c_str(), m.name.c_str(), s.mean, s.hd95, s.dsc, s.fe_ready ? "FE-ready" : "NOT FE-ready", s.seconds);
      if (c.group == "real") scores[c.name][m.name].push_back(s);
    }
    if (c.group == "real") groups.push_back(c.name);
  }
  for (const std::string& g : groups) {
    if (g == "real") continue;
    const std::size_t n = scores[g].begin()->second.size();
    std::printf("\n### %s (%zu case%s, %d fit iterations)\n\n", g.c_str(), n, n == 1 ? "" : "s", iterations);
    std::printf("| method | mean dist (mm) | HD95 (mm) | native DSC (min) | FE-ready | time (s) |\n|---|---|---|---|---|---|\n");
    for (const Method& m : chosen) {
      const std::vector<Score>& v = scores[g][m.name];
      Score mean;
      double min_dsc = 1;
      int ready = 0;
      for (const Score& s : v) {
        mean.mean += s.mean / v.size();
        mean.hd95 += s.hd95 / v.size();
        mean.dsc += s.dsc / v.size();
        mean.seconds += s.seconds / v.size();
        min_dsc = std::min(min_dsc, s.dsc);
        ready += s.fe_ready ? 1 : 0;
      }
      std::printf("| %s | %.3f | %.3f | %.4f (%.4f) | %d/%zu | %.2f |\n", m.name.c_str(), mean.mean, mean.hd95, mean.dsc,
                  min_dsc, ready, v.size(), mean.seconds);
    }
  }
  return 0;
}
