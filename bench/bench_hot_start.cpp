// The network alone (no refinement) on a phantom cohort's test split, against the true surfaces
// (issue 15's acceptance; docs/training.md): per organ the mean symmetric surface distance and
// HD95 (geo::surface_distances, 5000 samples per surface) of
//   net        the trained model's prediction (its own organ slot)
//   unknown    the same with the organ identity withheld (organ-agnostic slot)
//   ellipsoid  the cold fit's ellipsoid start (recon/template_start.h on the fit target's points)
//   fit        the 1000-iteration cold fit (FitOptions{}; cached like the pseudo-labels)
// with the network's FE checks (closed, genus 0, self-intersecting face pairs) and the paper's
// metrics of the prediction against the truth (CD eq. 8 in the truth's canonical frame, DSC on
// 64^3, NC, LS against the template sphere, ELC in the organ's canonical frame; with several
// models also the normalised scores eq. 14-15 across them).
//
// Usage: bench_hot_start COHORT_DIR MODEL.pmw [MODEL2.pmw ...] [--split test|val|train]
//        [--cache DIR] [--no-fit] [--subjects N]
// Prints markdown tables; one process per measurement keeps it simple to nice.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "geometry/icosphere.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/mesh_checks.h"
#include "geometry/metrics.h"
#include "recon/hot_start.h"
#include "recon/template_start.h"
#include "recon/train/pseudo_labels.h"
#include "recon/train/training_set.h"

namespace {

using namespace pm;
namespace train = pm::recon::train;

struct Row {
  std::string organ;
  double net = 0, net_hd95 = 0, unknown = 0, ellipsoid = 0, fit = -1;
  bool closed_genus0 = false;
  int self_intersections = 0;
  geo::MetricRow metrics;
};

geo::MetricRow paper_metrics(const geo::Mesh& out, const geo::Mesh& truth, const geo::MatX3d& sphere,
                             const geo::CanonicalFrame& organ_frame) {
  geo::MetricRow m;
  const geo::CanonicalFrame ref = geo::CanonicalFrame::of(truth.V);
  Rng rng(11);
  m.cd = geo::chamfer_distance(geo::Mesh{ref.to_canonical(out.V), out.F}, geo::Mesh{ref.to_canonical(truth.V), truth.F},
                               5000, rng);
  m.dsc = geo::dice_on_grid(out, truth, 64);
  m.nc = geo::normal_consistency(out);
  const geo::MatX3d canonical = organ_frame.to_canonical(out.V);
  m.ls = geo::laplacian_smoothing(sphere, canonical, out.F);
  m.elc = geo::edge_length_consistency(geo::Mesh{canonical, out.F});
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_hot_start COHORT_DIR MODEL.pmw [MODEL2.pmw ...] [--split test] [--cache DIR] [--no-fit] [--subjects N]\n");
    return 2;
  }
  const std::string cohort = argv[1];
  std::vector<std::string> models;
  std::string split_name = "test", cache = (std::filesystem::path(cohort) / "pseudo_labels").string();
  bool with_fit = true;
  int max_subjects = -1;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--split" && i + 1 < argc) split_name = argv[++i];
    else if (a == "--cache" && i + 1 < argc) cache = argv[++i];
    else if (a == "--no-fit") with_fit = false;
    else if (a == "--subjects" && i + 1 < argc) max_subjects = std::atoi(argv[++i]);
    else models.push_back(a);
  }
  const train::Split split = split_name == "val" ? train::Split::val : split_name == "train" ? train::Split::train : train::Split::test;
  const train::TrainingSet set = train::read_training_set(cohort);
  std::vector<int> cases = set.indices(split);
  if (max_subjects >= 0 && cases.size() > static_cast<std::size_t>(max_subjects) * set.organs.size())
    cases.resize(static_cast<std::size_t>(max_subjects) * set.organs.size());
  train::PseudoLabelOptions fit_options;  // FitOptions{} defaults, the network input's surface
  fit_options.cache_dir = cache;
  std::filesystem::create_directories(cache);
  const std::string fingerprint = train::fit_fingerprint(fit_options);

  std::vector<std::vector<Row>> results(models.size());
  std::vector<geo::MetricRow> model_means(models.size());
  for (std::size_t m = 0; m < models.size(); ++m) {
    recon::TrainedModel tm = recon::load_trained_model(models[m]);
    const geo::IcosphereHierarchy ico = geo::icosphere_hierarchy(tm.template_level);
    const geo::Mesh& sphere = ico.levels[static_cast<std::size_t>(tm.template_level)];
    std::map<std::string, geo::LabelMap> maps;
    for (int ci : cases) {
      const train::TrainingCase& c = set.cases[static_cast<std::size_t>(ci)];
      if (!maps.count(c.mask)) {
        maps.clear();
        maps.emplace(c.mask, geo::read_label_map(c.mask));
      }
      const geo::LabelMap& labels = maps.at(c.mask);
      const recon::OrganInput input = recon::make_organ_input(labels, c.label, c.mask, tm.input_options());
      const geo::Mesh truth = geo::read_mesh(c.truth);
      Row row;
      row.organ = c.organ;
      auto distance = [&](const geo::MatX3d& canonical, double* hd95 = nullptr) {
        Rng rng(1);
        const geo::SurfaceDistances d =
            geo::surface_distances(geo::Mesh{input.frame.to_world(canonical), sphere.F}, truth, 5000, rng);
        if (hd95) *hd95 = d.hd95;
        return d.mean_symmetric;
      };
      const geo::MatX3d pred = recon::predict_canonical(tm, input, recon::organ_slot(tm, c.organ));
      row.net = distance(pred, &row.net_hd95);
      row.unknown = distance(recon::predict_canonical(tm, input, recon::unknown_slot(tm)));
      const geo::Mesh out{input.frame.to_world(pred), sphere.F};
      const geo::MeshReport report = geo::check_mesh(out);
      row.closed_genus0 = report.boundary_edges == 0 && report.non_manifold_edges == 0 && report.components == 1 &&
                          report.genus == 0 && report.outward;
      row.self_intersections = static_cast<int>(report.self_intersections.size());
      row.metrics = paper_metrics(out, truth, sphere.V, input.frame);
      {
        recon::FitOptions fo;
        Rng rng(fo.seed);
        const recon::FitTarget target = recon::make_fit_target(input.initial.mesh, &input.initial.mask, fo, rng);
        row.ellipsoid = distance(recon::ellipsoid_start(sphere.V, target.target.points.cast<double>()));
      }
      if (with_fit && tm.template_level == fit_options.fit.template_level) {
        const std::string key = train::pseudo_label_key(labels, c.label, fit_options, fingerprint);
        const train::PseudoLabel fit = train::pseudo_label(input.initial, key, c.id, fit_options);
        row.fit = distance(fit.canonical);
      }
      results[m].push_back(row);
    }
  }
  for (std::size_t m = 0; m < models.size(); ++m) {
    std::printf("\n### %s (%s split, %zu organs)\n\n", models[m].c_str(), split_name.c_str(), results[m].size());
    std::printf("| organ | n | net mm | net HD95 | unknown slot mm | ellipsoid start mm | cold fit mm | net / fit | ellipsoid / net | closed genus 0 | self-int. pairs (organs) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<std::string> groups = set.organs;
    groups.push_back("all");
    for (const auto& g : groups) {
      Row sum;
      int n = 0, closed = 0, with_si = 0, si = 0;
      double fit_sum = 0;
      int fit_n = 0;
      for (const Row& r : results[m]) {
        if (g != "all" && r.organ != g) continue;
        ++n;
        sum.net += r.net;
        sum.net_hd95 += r.net_hd95;
        sum.unknown += r.unknown;
        sum.ellipsoid += r.ellipsoid;
        if (r.fit >= 0) {
          fit_sum += r.fit;
          ++fit_n;
        }
        closed += r.closed_genus0;
        si += r.self_intersections;
        with_si += r.self_intersections > 0;
        sum.metrics.cd += r.metrics.cd;
        sum.metrics.dsc += r.metrics.dsc;
        sum.metrics.nc += r.metrics.nc;
        sum.metrics.ls += r.metrics.ls;
        sum.metrics.elc += r.metrics.elc;
      }
      if (n == 0) continue;
      const double fit = fit_n ? fit_sum / fit_n : -1;
      std::printf("| %s | %d | %.3f | %.3f | %.3f | %.3f | %s | %s | %.2f | %d/%d | %d (%d) |\n", g.c_str(), n, sum.net / n,
                  sum.net_hd95 / n, sum.unknown / n, sum.ellipsoid / n, fit >= 0 ? std::to_string(fit).substr(0, 5).c_str() : "-",
                  fit >= 0 ? std::to_string(sum.net / n / fit).substr(0, 4).c_str() : "-", sum.ellipsoid / sum.net, closed, n,
                  si, with_si);
      if (g == "all") {
        model_means[m] = {sum.metrics.cd / n, sum.metrics.dsc / n, sum.metrics.nc / n, sum.metrics.elc / n, sum.metrics.ls / n};
      }
    }
  }
  std::printf("\n### paper metrics of the network's output against the true surfaces (means over the split)\n\n");
  std::printf("| model | CD (canonical) | DSC 64^3 | NC | LS | ELC |%s\n", models.size() > 1 ? " score CD | score DSC | score NC | score LS | score ELC | overall |" : "");
  std::printf("|---|---|---|---|---|---|%s\n", models.size() > 1 ? "---|---|---|---|---|---|" : "");
  const std::vector<geo::NormalizedScores> scores = models.size() > 1 ? geo::normalized_scores(model_means)
                                                                      : std::vector<geo::NormalizedScores>{};
  for (std::size_t m = 0; m < models.size(); ++m) {
    const geo::MetricRow& r = model_means[m];
    std::printf("| %s | %.5f | %.4f | %.5f | %.6f | %.6f |", models[m].c_str(), r.cd, r.dsc, r.nc, r.ls, r.elc);
    if (!scores.empty())
      std::printf(" %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |", scores[m].cd, scores[m].dsc, scores[m].nc, scores[m].ls,
                  scores[m].elc, scores[m].overall);
    std::printf("\n");
  }
  return 0;
}
