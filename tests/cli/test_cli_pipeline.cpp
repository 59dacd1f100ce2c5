// info, surface and fit as a user runs them, on a generated phantom subject: outputs, JSON and
// logs checked, one-line errors, nothing left behind.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/json.h"
#include "geometry/io/nifti.h"
#include "recon/fit.h"
#include "tests/support/phantom_files.h"
#include "tests/support/run.h"

using pm::test::run_cli;
namespace fs = std::filesystem;

namespace {

struct Dir {
  fs::path path;
  Dir() : path(fs::temp_directory_path() / ("pelvimesh_test_cli_pipeline_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace

TEST_CASE("info on a NIfTI label map and on a mesh") {
  Dir dir;
  const auto& phantom = pm::test::phantom_files();
  const pm::geo::LabelMap labels = pm::geo::read_label_map(phantom.labels);
  const long long bladder_voxels = std::count(labels.data.begin(), labels.data.end(), 1);
  auto r = run_cli("info " + phantom.labels + " --json " + (dir / "info.json"));
  CHECK(r.exit_code == 0);
  CHECK(r.out.find(std::to_string(labels.dims[0]) + " x " + std::to_string(labels.dims[1]) + " x " +
                   std::to_string(labels.dims[2])) != std::string::npos);
  CHECK(r.out.find("PIL") != std::string::npos);  // the phantom's sagittal grid
  CHECK(r.out.find("1: " + std::to_string(bladder_voxels) + " voxels") != std::string::npos);
  const pm::Json info = pm::Json::read(dir / "info.json");
  REQUIRE(info.elements().size() == 1);
  CHECK(info.elements()[0].at("orientation").as_string() == "PIL");
  CHECK(info.elements()[0].at("labels").elements().size() == 3);
  CHECK(info.elements()[0].at("labels").elements()[0].at("voxels").as_int() == bladder_voxels);
  auto m = run_cli("info " + phantom.bladder);
  CHECK(m.exit_code == 0);
  CHECK(m.out.find("genus 0") != std::string::npos);
  CHECK(m.out.find("FE-ready") != std::string::npos);
  auto bad = run_cli("info " + (dir / "missing.nii.gz"));
  CHECK(bad.exit_code == 1);
  CHECK(lines(bad.err) == 1);
  CHECK(bad.err.find("missing.nii.gz") != std::string::npos);
}

TEST_CASE("surface writes an FE-ready mesh; bad input exits 1 with one line and writes nothing") {
  Dir dir;
  const std::string mask = pm::test::phantom_files().labels;
  auto several = run_cli("surface " + mask + " -o " + (dir / "p.stl"));  // three labels: which one?
  CHECK(several.exit_code == 2);
  CHECK(several.err.find("choose one with --label") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "p.stl"));
  auto ok = run_cli("surface " + mask + " --label 2 --smooth taubin -o " + (dir / "p.stl") + " --json " + (dir / "p.json"));
  CHECK(ok.exit_code == 0);
  CHECK(ok.out.find("FE-ready") != std::string::npos);
  CHECK(fs::exists(dir / "p.stl"));
  const auto summary = pm::Json::read(dir / "p.json");
  CHECK(summary.at("fe_ready").as_bool());
  CHECK(summary.at("smooth").as_string() == "taubin");
  CHECK(summary.at("native_dsc").as_number() > 0.95);
  // The output exists now: refused without --force, replaced with it.
  CHECK(run_cli("surface " + mask + " --label 2 -o " + (dir / "p.stl")).exit_code == 1);
  CHECK(run_cli("surface " + mask + " --label 2 -o " + (dir / "p.stl") + " --force").exit_code == 0);
  auto absent = run_cli("surface " + mask + " --label 7 -o " + (dir / "q.stl"));
  CHECK(absent.exit_code == 1);
  CHECK(lines(absent.err) == 1);
  CHECK(absent.err.find("label 7 is absent") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "q.stl"));
  auto usage = run_cli("surface " + mask + " --label 2 --smooth wobble -o " + (dir / "q.stl"));
  CHECK(usage.exit_code == 2);
  // A corrupt file.
  {
    std::FILE* f = std::fopen((dir / "bad.nii.gz").c_str(), "wb");
    std::fputs("not a nifti file at all", f);
    std::fclose(f);
  }
  auto corrupt = run_cli("surface " + (dir / "bad.nii.gz") + " -o " + (dir / "q.stl"));
  CHECK(corrupt.exit_code == 1);
  CHECK(lines(corrupt.err) == 1);
  CHECK_FALSE(fs::exists(dir / "q.stl"));
  // An output may never replace an input, even with --force: the mask is not even a surface
  // format, so the output's extension refuses it first (the matrix of test_cli_bad_input.cpp has
  // an output equal to an input of its own format).
  auto self = run_cli("surface " + mask + " --label 2 -o " + mask + " --force");
  CHECK(self.exit_code == 2);
  CHECK(self.err.find("-o: " + mask + ": expected a .stl") != std::string::npos);
}

TEST_CASE("fit: usage errors, and a short run whose JSON summary and convergence log agree") {
  Dir dir;
  const std::string mask = pm::test::phantom_files().labels;
  CHECK(run_cli("fit " + mask + " --label 2").exit_code == 2);  // no output given
  CHECK(run_cli("fit " + mask + " --label 2 --labels a=2 -o x.stl").exit_code == 2);
  CHECK(run_cli("fit " + mask + " --label 2 --data voxels -o " + (dir / "x.stl")).exit_code == 2);
  CHECK_FALSE(fs::exists(dir / "x.stl"));
  auto r = run_cli("fit " + mask + " --label 2 --iterations 60 --template-level 3 -o " + (dir / "fit.stl") + " --log " +
                   (dir / "log.csv") + " --log-every 20 --json " + (dir / "fit.json"));
  REQUIRE(r.exit_code == 0);
  CHECK(fs::exists(dir / "fit.stl"));

  const auto summary = pm::Json::read(dir / "fit.json");
  CHECK(summary.at("input").as_string() == mask);
  REQUIRE(summary.at("organs").elements().size() == 1);
  const pm::Json& organ = summary.at("organs").elements()[0];
  CHECK(organ.at("organ").as_string() == "label2");
  REQUIRE(organ.at("labels").elements().size() == 1);
  CHECK(organ.at("labels").elements()[0].as_int() == 2);
  CHECK(organ.at("output").as_string() == dir / "fit.stl");
  CHECK(organ.at("iterations").as_int() == 60);
  CHECK(organ.at("vertices").as_int() == 642);  // level 3
  CHECK(organ.at("faces").as_int() == 1280);
  CHECK(organ.at("fe_ready").as_bool());
  CHECK(organ.at("self_intersections").as_int() == 0);
  CHECK(organ.at("native_dsc").as_number() > 0.8);
  CHECK(organ.at("native_dsc").as_number() <= 1.0);
  CHECK(organ.at("volume_ml").as_number() == doctest::Approx(organ.at("mask_volume_ml").as_number()).epsilon(0.15));

  // The log: header, a row every 20 iterations, then the output's row (iteration 60).
  const auto rows = read_csv(dir / "log.csv");
  REQUIRE(rows.size() == 5);
  CHECK(rows[0] == std::vector<std::string>{"organ", "iteration", "total", "chamfer", "edge", "laplacian", "normal",
                                            "laplacian_norm", "normal_consistency", "dsc"});
  const pm::optim::ObjectiveWeights w = pm::recon::default_fit_objective().weights;
  REQUIRE(w.edge_length == 0.0);  // the log has no column for it
  for (std::size_t k = 1; k < rows.size(); ++k) {
    CAPTURE(k);
    REQUIRE(rows[k].size() == 10);
    CHECK(rows[k][0] == "label2");
    CHECK(std::stoi(rows[k][1]) == 20 * static_cast<int>(k - 1));
    const double total = std::stod(rows[k][2]), chamfer = std::stod(rows[k][3]), edge = std::stod(rows[k][4]),
                 laplacian = std::stod(rows[k][5]), normal = std::stod(rows[k][6]), laplacian_norm = std::stod(rows[k][7]),
                 consistency = std::stod(rows[k][8]), dsc = std::stod(rows[k][9]);
    // The total is the weighted sum of the logged terms (the weights of the default objective).
    CHECK(total == doctest::Approx(w.chamfer * chamfer + w.edge * edge + w.laplacian * laplacian + w.normal * normal +
                                   w.laplacian_norm * laplacian_norm + w.normal_consistency * consistency)
                       .epsilon(1e-5));
    CHECK(dsc > 0.0);
    CHECK(dsc <= 1.0);
  }
  // The last row is the output's: the JSON's loss, chamfer and DSC; the fit improved on its start.
  const auto& last = rows.back();
  CHECK(std::stod(last[2]) == doctest::Approx(organ.at("final_loss").as_number()).epsilon(1e-6));
  CHECK(std::stod(last[3]) == doctest::Approx(organ.at("final_chamfer").as_number()).epsilon(1e-6));
  CHECK(std::stod(last[9]) == doctest::Approx(organ.at("native_dsc").as_number()).epsilon(1e-5));
  CHECK(std::stod(last[2]) < std::stod(rows[1][2]));
  CHECK(std::stod(last[9]) > std::stod(rows[1][9]));

  // The paper's objective stays selectable: its terms are the ones logged.
  auto paper = run_cli("fit " + mask + " --label 2 --iterations 20 --template-level 3 --paper-objective -o " +
                       (dir / "paper.stl") + " --log " + (dir / "paper.csv") + " --log-every 10");
  REQUIRE(paper.exit_code == 0);
  const auto paper_rows = read_csv(dir / "paper.csv");
  REQUIRE(paper_rows.size() >= 2);
  CHECK(std::stod(paper_rows[1][5]) > 0);    // Laplacian
  CHECK(std::stod(paper_rows[1][6]) > 0);    // normal
  CHECK(std::stod(paper_rows[1][7]) == 0);   // |Laplacian| off
  CHECK(std::stod(paper_rows[1][8]) == 0);   // normal consistency off

  // --iterations N alone is exactly N (above: no rerun, "retried_below_dsc" null). With
  // --min-native-dsc a fit below it runs again with twice the iterations; above 1 every fit is.
  CHECK(organ.at("retried_below_dsc").is_null());
  auto again = run_cli("fit " + mask + " --label 2 --iterations 30 --template-level 3 --min-native-dsc 1.5 -o " +
                       (dir / "again.stl") + " --json " + (dir / "again.json"));
  REQUIRE(again.exit_code == 0);
  CHECK(again.out.find("90 iterations (60 of them a rerun: the first ended at native DSC") != std::string::npos);
  const pm::Json again_summary = pm::Json::read(dir / "again.json");
  const pm::Json& a = again_summary.at("organs").elements()[0];
  CHECK(a.at("iterations").as_int() == 90);
  const pm::Json& retry = a.at("retried_below_dsc");
  CHECK(retry.at("iterations").as_int() == 60);
  CHECK(retry.at("first_native_dsc").as_number() > 0.5);
  CHECK(retry.at("first_native_dsc").as_number() < 1.0);
  CHECK(retry.at("kept").is_bool());
  CHECK(a.at("fe_ready").as_bool());
  CHECK(run_cli("fit " + mask + " --label 2 --min-native-dsc -1 -o " + (dir / "bad.stl")).exit_code == 2);
  CHECK_FALSE(fs::exists(dir / "bad.stl"));
}
