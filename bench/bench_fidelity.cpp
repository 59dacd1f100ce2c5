// Fidelity of the reconstructions against the true surfaces over slice placements (issue 18):
// the three real atlas meshes and phantom test subjects, each rasterised as a sagittal MRI label
// map (5 mm slices, 0.7 mm in-plane, partial volume) at `--placements` placements (slice phase
// k / P, a tilt up to 10 degrees: recon/phantom/placement.h), reconstructed by marching cubes
// (+ each classic smoother), slice interpolation and the cold-start fit in its variants; each
// judged by mean symmetric point-to-surface distance and HD95 to the true mesh (mm) and by native
// DSC against the mask. Prints one markdown table per case group (mean and worst over cases
// and placements).
//
// With --out DIR it also writes, per organ and placement, DIR/<organ>/p<k>/{mask.nii.gz,
// truth.stl, meta.json, <method>.stl, ours.json}, for bench/run_fidelity.sh to judge with
// ../shared/peers/peer_fidelity.py in the same run (--masks-only: the masks and truths alone).
//
// Usage: bench_fidelity SHARED_DATA_DIR [--subjects N] [--placements P] [--iterations K]
//                       [--methods a,b,...] [--organs a,b,...] [--out DIR] [--masks-only]
//   SHARED_DATA_DIR  holds real/meshes/hra_*.stl
//   --subjects N     phantom test subjects (default 10; 0: real meshes only)
//   --placements P   placements per organ (default 8)
//   --methods        subset of the method names below, separated by commas (a comma followed by a
//                    space is part of a name) (default: all)
//   --organs         subset of the case names (hra_male_bladder, P002_bladder, ...)
//   --only-placements  subset of the placements (e.g. 0,4)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/file_io.h"
#include "common/json.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/mesh_checks.h"
#include "geometry/metrics.h"
#include "geometry/smoothing.h"
#include "recon/fit.h"
#include "recon/initial_surface.h"
#include "recon/organ_summary.h"
#include "recon/phantom/cohort.h"
#include "recon/phantom/phantom.h"
#include "recon/phantom/placement.h"

namespace {

using namespace pm;

// One organ under one placement.
struct Case {
  std::string group;  // "hra_male_bladder", ..., "phantom bladder", ...
  std::string name;   // organ name, e.g. "s041_bladder"
  int placement = 0;
  phantom::Placement where;
  geo::Mesh truth;
  geo::LabelMap labels;
  int label = 1;
};

struct Inputs {
  const recon::InitialSurface& mc;
  const recon::InitialSurface& interpolated;
  const recon::InitialSurface& mc_raw;  // marching cubes of the cleaned mask, handles kept
};

struct Method {
  std::string name;
  std::function<geo::Mesh(const Inputs&)> run;
};

struct Score {
  double mean = 0, hd95 = 0, dsc = 0, seconds = 0;
  bool fe_ready = false;
};

// The initial surface a fit variant starts from (and, with FitData::initial_surface, is fitted to).
enum class Start { interpolated, mc, mc_raw };

std::vector<Method> methods(int iterations) {
  std::vector<Method> m;
  auto smoothed = [](geo::Smoother s) { return [s](const Inputs& in) { return geo::smooth(in.mc.mesh, s); }; };
  // A fit from the default options changed by `configure` (run with the bench's iteration count
  // unless `configure` sets its own).
  auto fitted = [iterations](auto configure, Start start = Start::interpolated) {
    return [=](const Inputs& in) {
      recon::FitOptions o;
      o.iterations = iterations;
      configure(o);
      const recon::InitialSurface& initial =
          start == Start::interpolated ? in.interpolated : start == Start::mc ? in.mc : in.mc_raw;
      return recon::fit_template(initial.mesh, o, &initial.mask).mesh;
    };
  };
  m.push_back({"mc", smoothed(geo::Smoother::none)});
  m.push_back({"mc+laplacian", smoothed(geo::Smoother::laplacian)});
  m.push_back({"mc+taubin", smoothed(geo::Smoother::taubin)});
  m.push_back({"mc+hc", smoothed(geo::Smoother::hc)});
  m.push_back({"mc+windowed-sinc", smoothed(geo::Smoother::windowed_sinc)});
  m.push_back({"interpolated", [](const Inputs& in) { return in.interpolated.mesh; }});

  // The paper's objective from the unit sphere on the marching-cubes surface, no repairs.
  auto paper = [](recon::FitOptions& o) {
    o.data = recon::FitData::initial_surface;
    o.objective = recon::paper_objective();
    o.target_points = 5000;
    o.start_shape = recon::FitStart::sphere;
    o.coarse_levels = 0;
    o.untangle = false;
    o.final_lr_factor = 1.0;
  };
  m.push_back({"fit paper (mc target)", fitted(paper, Start::mc)});
  // The PyTorch3D recipe of peer_fidelity.py in pelvimesh's engine (20000 points on the
  // marching-cubes surface, SGD lr 1 momentum 0.9, 2000 steps from the unit sphere).
  auto torch3d = [](recon::FitOptions& o) {
    o.data = recon::FitData::initial_surface;
    o.iterations = 2000;
    o.target_points = 20000;
    o.objective.weights = {.chamfer = 1, .edge = 0, .laplacian = 0, .normal = 0, .normal_consistency = 0.01,
                           .edge_length = 1, .laplacian_norm = 0.1};
    o.optimizer = recon::Optimizer::sgd_momentum;
    o.learning_rate = 1.0;
    o.momentum = 0.9;
    o.start_shape = recon::FitStart::sphere;
    o.coarse_levels = 0;
    o.untangle = false;
    o.final_lr_factor = 1.0;
  };
  m.push_back({"torch3d recipe (pelvimesh engine)", fitted(torch3d, Start::mc)});
  // Why the recipe is closer on bladders: one change at a time (docs/fidelity.md).
  m.push_back({"why: recipe, interpolated target", fitted(torch3d, Start::interpolated)});
  m.push_back({"why: recipe, 5000 target points", fitted([=](recon::FitOptions& o) { torch3d(o); o.target_points = 5000; }, Start::mc)});
  m.push_back({"why: recipe, edge term of eq. 4", fitted([=](recon::FitOptions& o) { torch3d(o); o.objective.weights.edge_length = 0; o.objective.weights.edge = 1; }, Start::mc)});
  m.push_back({"why: recipe, squared Laplacian 2", fitted([=](recon::FitOptions& o) { torch3d(o); o.objective.weights.laplacian_norm = 0; o.objective.weights.laplacian = 2; }, Start::mc)});
  m.push_back({"why: recipe, no consistency", fitted([=](recon::FitOptions& o) { torch3d(o); o.objective.weights.normal_consistency = 0; }, Start::mc)});
  m.push_back({"why: recipe, Adam 1000", fitted([=](recon::FitOptions& o) { torch3d(o); o.optimizer = recon::Optimizer::adam; o.learning_rate = 0.01; o.iterations = 1000; }, Start::mc)});
  // From the previous default on the marching-cubes target towards the new default.
  auto previous = [](recon::FitOptions& o) {  // the default fit of session 4
    o.data = recon::FitData::initial_surface;
    o.objective = recon::interpolation_fit_objective();
    o.target_points = 5000;
    o.final_lr_factor = 1.0;
  };
  m.push_back({"fit interpolation (previous default)", fitted(previous)});
  auto previous_mc = [=](recon::FitOptions& o) { previous(o); o.target_points = 20000; };
  m.push_back({"why: previous on mc, 20000", fitted(previous_mc, Start::mc)});
  m.push_back({"why: + Laplacian 0.1", fitted([=](recon::FitOptions& o) { previous_mc(o); o.objective.weights.laplacian = 0.1; }, Start::mc)});
  auto lapnorm = [=](recon::FitOptions& o) { previous_mc(o); o.objective.weights.laplacian = 0; o.objective.weights.laplacian_norm = 0.1; };
  m.push_back({"why: + unsquared Laplacian 0.1", fitted(lapnorm, Start::mc)});
  m.push_back({"why: + consistency instead of normal", fitted([=](recon::FitOptions& o) { lapnorm(o); o.objective.weights.normal = 0; o.objective.weights.normal_consistency = 0.01; }, Start::mc)});
  m.push_back({"why: + SGD 2000", fitted([=](recon::FitOptions& o) { lapnorm(o); o.optimizer = recon::Optimizer::sgd_momentum; o.learning_rate = 1.0; o.iterations = 2000; }, Start::mc)});

  m.push_back({"fit default", fitted([](recon::FitOptions&) {})});
  // The variants below were measured (docs/fidelity.md) against the default objective of sessions
  // 7-12, so they start from its weights.
  auto session7 = [](std::function<void(recon::FitOptions&)> change) {
    return [=](recon::FitOptions& o) {
      o.objective = recon::session7_fit_objective();
      change(o);
    };
  };
  m.push_back({"fit session-7 weights, interpolated data", fitted(session7([](recon::FitOptions& o) { o.data = recon::FitData::initial_surface; }))});
  m.push_back({"fit lapnorm 0.2", fitted(session7([](recon::FitOptions& o) { o.objective.weights.laplacian_norm = 0.2; }))});
  m.push_back({"fit lapnorm 0.3", fitted(session7([](recon::FitOptions& o) { o.objective.weights.laplacian_norm = 0.3; }))});
  m.push_back({"fit 5000", fitted(session7([](recon::FitOptions& o) { o.target_points = 5000; }))});
  m.push_back({"fit L5", fitted(session7([](recon::FitOptions& o) { o.template_level = 5; o.coarse_levels = 3; }))});
  m.push_back({"fit L5 lapnorm 0.2", fitted(session7([](recon::FitOptions& o) { o.template_level = 5; o.coarse_levels = 3; o.objective.weights.laplacian_norm = 0.2; }))});
  m.push_back({"fit L5 lapnorm 0.4", fitted(session7([](recon::FitOptions& o) { o.template_level = 5; o.coarse_levels = 3; o.objective.weights.laplacian_norm = 0.4; }))});
  m.push_back({"fit L5 2000", fitted(session7([](recon::FitOptions& o) { o.template_level = 5; o.coarse_levels = 3; o.iterations = 2000; }))});
  m.push_back({"fit 2000", fitted(session7([](recon::FitOptions& o) { o.iterations = 2000; }))});
  m.push_back({"fit constant rate", fitted(session7([](recon::FitOptions& o) { o.final_lr_factor = 1.0; }))});
  // Session 13: the edge term's weight (eq. 4) and the unsquared Laplacian's, around the
  // default's 0.1 and 0.175.
  auto weights = [](double edge, double laplacian_norm) {
    return [=](recon::FitOptions& o) { o.objective.weights.edge = edge; o.objective.weights.laplacian_norm = laplacian_norm; };
  };
  m.push_back({"fit session-7 weights", fitted(session7([](recon::FitOptions&) {}))});
  m.push_back({"fit edge 0.3", fitted(weights(0.3, 0.1))});
  m.push_back({"fit edge 0.1", fitted(weights(0.1, 0.1))});
  m.push_back({"fit edge 0.1 lapnorm 0.15", fitted(weights(0.1, 0.15))});
  m.push_back({"fit edge 0.3 lapnorm 0.15", fitted(weights(0.3, 0.15))});
  m.push_back({"fit edge 0.1 lapnorm 0.2", fitted(weights(0.1, 0.2))});
  return m;
}

std::string file_name(const std::string& method) {
  std::string s;
  for (char c : method) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '+') ? c : '_';
  while (!s.empty() && s.back() == '_') s.pop_back();
  return s;
}

bool chosen(const std::vector<std::string>& only, const std::string& name) {
  return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
}

// Every organ of the study at every placement, real first.
std::vector<Case> cases(const std::string& shared, int subjects, int placements, const std::vector<std::string>& organs) {
  std::vector<Case> out;
  for (const std::string name : {"hra_male_bladder", "hra_female_uterus", "hra_male_rectum"}) {
    if (!chosen(organs, name)) continue;
    const geo::Mesh mesh = geo::read_mesh(shared + "/real/meshes/" + name + ".stl");
    for (int k = 0; k < placements; ++k) {
      const phantom::Placement p = phantom::placement(k, placements);
      phantom::PlacedAnatomy placed = phantom::place({&mesh}, {1}, p);
      out.push_back({name, name, k, p, std::move(placed.truth[0]), std::move(placed.labels), 1});
    }
  }
  const int cohort = 50;  // the test split of a 50-subject cohort (seed 0): 10 subjects
  const std::vector<phantom::Split> split = phantom::assign_splits(cohort, 0);
  phantom::PhantomOptions options;
  int taken = 0;
  for (int i = 0; i < cohort && taken < subjects; ++i) {
    if (split[static_cast<std::size_t>(i)] != phantom::Split::test) continue;
    ++taken;
    const std::string id = phantom::subject_id(i, cohort);
    bool wanted = false;
    for (phantom::Organ organ : phantom::kOrgans) wanted |= chosen(organs, id + "_" + phantom::organ_name(organ));
    if (!wanted) continue;
    const phantom::Subject s = phantom::generate_subject(0, i, options);
    const std::vector<const geo::Mesh*> meshes{&s.surfaces[0], &s.surfaces[1], &s.surfaces[2]};
    const std::vector<int> labels(options.labels.begin(), options.labels.end());
    for (int k = 0; k < placements; ++k) {
      const phantom::Placement p = phantom::placement(k, placements);
      const phantom::PlacedAnatomy placed = phantom::place(meshes, labels, p, options.mri);
      for (phantom::Organ organ : phantom::kOrgans) {
        const int o = static_cast<int>(organ);
        const std::string name = id + "_" + phantom::organ_name(organ);
        if (!chosen(organs, name)) continue;
        out.push_back({std::string("phantom ") + phantom::organ_name(organ), name, k, p,
                       placed.truth[static_cast<std::size_t>(o)], placed.labels, labels[static_cast<std::size_t>(o)]});
      }
    }
  }
  return out;
}

Json score_json(const Score& s) {
  Json j = Json::object();
  j["mssd_mm"] = s.mean;
  j["hd95_mm"] = s.hd95;
  j["native_dsc"] = s.dsc;
  j["fe_ready"] = s.fe_ready;
  j["seconds"] = s.seconds;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: bench_fidelity SHARED_DATA_DIR [--subjects N] [--placements P] [--iterations K] "
                 "[--methods a,b] [--organs a,b] [--out DIR] [--masks-only]\n");
    return 2;
  }
  const std::string shared = argv[1];
  int subjects = 10, placements = 8, iterations = 1000;
  bool masks_only = false;
  std::string out_dir;
  std::vector<std::string> only, organs;
  std::vector<int> only_placements;
  // Items separated by commas; a comma followed by a space belongs to the name ("fit session-7
  // weights, interpolated data" is one method).
  auto list = [](const std::string& text) {
    std::vector<std::string> items;
    if (text.empty()) return items;
    items.emplace_back();
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] == ',' && (i + 1 == text.size() || text[i + 1] != ' ')) items.emplace_back();
      else items.back() += text[i];
    }
    return items;
  };
  for (int a = 2; a < argc; ++a) {
    const std::string flag = argv[a];
    if (flag == "--masks-only") {
      masks_only = true;
      continue;
    }
    if (a + 1 >= argc) {
      std::fprintf(stderr, "bench_fidelity: %s needs a value\n", flag.c_str());
      return 2;
    }
    const char* value = argv[++a];
    if (flag == "--subjects") subjects = std::atoi(value);
    else if (flag == "--placements") placements = std::atoi(value);
    else if (flag == "--iterations") iterations = std::atoi(value);
    else if (flag == "--methods") only = list(value);
    else if (flag == "--organs") organs = list(value);
    else if (flag == "--only-placements") {
      for (const std::string& k : list(value)) only_placements.push_back(std::atoi(k.c_str()));
    }
    else if (flag == "--out") out_dir = value;
    else {
      std::fprintf(stderr, "bench_fidelity: unknown option %s\n", flag.c_str());
      return 2;
    }
  }
  if (masks_only && out_dir.empty()) {
    std::fprintf(stderr, "bench_fidelity: --masks-only needs --out DIR\n");
    return 2;
  }
  std::vector<Method> chosen_methods;
  for (const Method& m : methods(iterations))
    if (chosen(only, m.name)) chosen_methods.push_back(m);

  // scores[group][method] over the cases and placements of the group.
  std::map<std::string, std::map<std::string, std::vector<Score>>> scores;
  std::vector<std::string> groups;
  for (const Case& c : cases(shared, subjects, placements, organs)) {
    if (!only_placements.empty() &&
        std::find(only_placements.begin(), only_placements.end(), c.placement) == only_placements.end())
      continue;
    if (std::find(groups.begin(), groups.end(), c.group) == groups.end()) groups.push_back(c.group);
    std::string dir;
    if (!out_dir.empty()) {
      dir = out_dir + "/" + c.name + "/p" + std::to_string(c.placement);
      std::filesystem::create_directories(dir);
      geo::write_label_map(dir + "/mask.nii.gz", c.labels);
      geo::write_mesh(dir + "/truth.stl", c.truth);
      Json meta = Json::object();
      meta["group"] = c.group;
      meta["organ"] = c.name;
      meta["placement"] = c.placement;
      meta["label"] = c.label;
      meta["slice_phase"] = c.where.slice_phase;
      meta["tilt_deg"] = c.where.tilt_deg;
      meta["tilt_axis"] = Json::array({c.where.tilt_axis.x(), c.where.tilt_axis.y(), c.where.tilt_axis.z()});
      write_file_atomic(dir + "/meta.json", meta.dump(1) + "\n");
      if (masks_only) continue;
    }
    recon::InitialSurfaceOptions mc_options, interpolated_options;
    interpolated_options.method = recon::SurfaceMethod::slice_interpolation;
    const recon::InitialSurface mc = recon::initial_surface(c.labels, {c.label}, c.name, mc_options);
    const recon::InitialSurface interpolated = recon::initial_surface(c.labels, {c.label}, c.name, interpolated_options);
    recon::InitialSurfaceOptions raw_options;
    raw_options.remove_handles = false;
    const recon::InitialSurface mc_raw = recon::initial_surface(c.labels, {c.label}, c.name, raw_options);
    Json ours = Json::object();
    for (const Method& m : chosen_methods) {
      const auto t0 = std::chrono::steady_clock::now();
      const geo::Mesh mesh = m.run(Inputs{mc, interpolated, mc_raw});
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
      std::fprintf(stderr, "%-18s p%d %-28s mean %.3f mm  hd95 %.3f mm  DSC %.4f  %s  %.2f s\n", c.name.c_str(),
                   c.placement, m.name.c_str(), s.mean, s.hd95, s.dsc, s.fe_ready ? "FE-ready" : "NOT FE-ready",
                   s.seconds);
      if (!dir.empty()) {
        geo::write_mesh(dir + "/" + file_name(m.name) + ".stl", mesh);
        ours[m.name] = score_json(s);
      }
    }
    if (!dir.empty()) write_file_atomic(dir + "/ours.json", ours.dump(1) + "\n");
  }
  if (masks_only) return 0;
  for (const std::string& g : groups) {
    const std::size_t n = scores[g].begin()->second.size();
    std::printf("\n### %s (%zu organ placements, %d fit iterations)\n\n", g.c_str(), n, iterations);
    std::printf(
        "| method | mean dist (mm) | worst | HD95 (mm) | worst | native DSC | worst | FE-ready | time (s) |\n"
        "|---|---|---|---|---|---|---|---|---|\n");
    for (const Method& m : chosen_methods) {
      const std::vector<Score>& v = scores[g][m.name];
      Score mean, worst;
      worst.dsc = 1;
      int ready = 0;
      for (const Score& s : v) {
        mean.mean += s.mean / v.size();
        mean.hd95 += s.hd95 / v.size();
        mean.dsc += s.dsc / v.size();
        mean.seconds += s.seconds / v.size();
        worst.mean = std::max(worst.mean, s.mean);
        worst.hd95 = std::max(worst.hd95, s.hd95);
        worst.dsc = std::min(worst.dsc, s.dsc);
        ready += s.fe_ready ? 1 : 0;
      }
      std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.4f | %.4f | %d/%zu | %.2f |\n", m.name.c_str(), mean.mean,
                  worst.mean, mean.hd95, worst.hd95, mean.dsc, worst.dsc, ready, v.size(), mean.seconds);
    }
  }
  return 0;
}
