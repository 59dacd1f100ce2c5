#include <cstdio>
#include <iostream>

#include "common/json.h"
#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/mesh_measures.h"
#include "geometry/mesh_checks.h"
#include "recon/cli/args.h"
#include "recon/cli/limit_args.h"
#include "recon/cli/outputs.h"
#include "recon/phantom/rasterize.h"

namespace pm::cli {

namespace {

std::vector<int> parse_labels(const std::string& text, std::size_t count) {
  std::vector<int> labels;
  if (text.empty()) {
    for (std::size_t m = 0; m < count; ++m) labels.push_back(static_cast<int>(m) + 1);
    return labels;
  }
  try {
    labels = phantom::parse_label_list(text, "--labels");
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
  if (labels.size() != count) throw UsageError("--labels: one label per mesh expected");
  return labels;
}

}  // namespace

int run_rasterize(int argc, char** argv) {
  return run_guarded("rasterize", [&] {
    const phantom::SagittalMriOptions mri_defaults;  // the library's (recon/phantom/mri_grid.h)
    char grid_text[160];
    std::snprintf(grid_text, sizeof grid_text, "%.2f x %.2f mm,\n%d x %d, %g mm slices left-right", mri_defaults.fov_mm / mri_defaults.matrix_i,
                  mri_defaults.fov_mm / mri_defaults.matrix_i, mri_defaults.matrix_i, mri_defaults.matrix_j,
                  mri_defaults.slice_spacing_mm);
    ArgParser args("rasterize",
                   "Rasterises closed meshes (world mm) into a label map with partial volume: a voxel gets a\n"
                   "mesh's label when the mesh fills >= 50% of it. The grid is that of a reference image\n"
                   "(--like) or a sagittal pelvic MRI around the meshes (--sagittal-mri: " + std::string(grid_text) +
                       "). Earlier meshes win where two claim a voxel.");
    std::vector<std::string> meshes;
    std::string like, out, labels_text, json_path;
    bool sagittal = false, force = false, allow_open = false;
    Limits limits;
    double obliquity = mri_defaults.max_obliquity_deg, slice_phase = 0.0;
    int supersample = phantom::RasterizeOptions{}.supersample, threads = 0;
    std::uint64_t seed = 0;
    args.positional("MESH", "closed triangle meshes (.stl .obj .ply .off .vtk)", &meshes, 1, -1);
    args.option("like", 0, "REF", "use the grid (dims and affine) of this NIfTI image", &like);
    args.flag("sagittal-mri", "use a sagittal T2 pelvic MRI grid placed around the meshes", &sagittal);
    args.option("labels", 0, "L1,L2,...", "label of each mesh (default 1, 2, ...)", &labels_text);
    args.option("supersample", 0, "S", "partial-volume samples per voxel axis", &supersample, Range::between(1, 16));
    args.option("obliquity", 0, "DEG", "with --sagittal-mri: largest random tilt of the grid", &obliquity,
                Range::between(0, 15));
    args.option("slice-phase", 0, "F", "with --sagittal-mri: shift of the slices, in [0, 1) slice spacings", &slice_phase);
    args.option("seed", 0, "S", "random seed of the tilt", &seed);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    args.flag("allow-open", "rasterise open or self-intersecting meshes too (with a warning; the volume is then ill-defined)",
              &allow_open);
    limit_options(args, limits, {LimitKind::image, LimitKind::voxels});
    args.option("output", 'o', "MASK", "output label map (.nii or .nii.gz)", &out);
    args.flag("force", "overwrite an existing output", &force);
    args.option("json", 0, "FILE", "per-mesh volumes (mesh and mask) as JSON", &json_path);
    if (!args.parse(argc, argv, 2)) return 0;
    if (out.empty()) throw UsageError("missing -o MASK (see pelvimesh rasterize --help)");
    if (sagittal == !like.empty()) throw UsageError("give exactly one of --like REF and --sagittal-mri");
    if (!sagittal && obliquity > 0.0) throw UsageError("--obliquity needs --sagittal-mri");
    if (!(slice_phase >= 0.0 && slice_phase < 1.0)) throw UsageError("--slice-phase: must be in [0, 1)");
    if (!sagittal && slice_phase > 0.0) throw UsageError("--slice-phase needs --sagittal-mri");
    const std::vector<int> labels = parse_labels(labels_text, meshes.size());
    std::vector<std::string> inputs = meshes;
    if (!like.empty()) inputs.push_back(like);
    OutputSet outputs(overwrite_if(force), inputs);
    nifti_output(outputs, out, "-o");
    json_output(outputs, json_path, "--json");
    ThreadLimit limit(threads);

    std::vector<geo::Mesh> loaded;
    std::vector<std::string> warnings;
    for (const auto& path : meshes) {
      note_activity("reading " + path);
      loaded.push_back(geo::read_mesh(path));
      geo::check_coordinates_mm(loaded.back(), path);
      // Inside and outside need a closed, non-self-intersecting surface (half a bladder would
      // fill a box): refused, or rasterised with a warning under --allow-open.
      const geo::MeshReport r = geo::check_mesh(loaded.back());
      std::string problem;
      if (r.boundary_edges > 0) problem = "not closed (" + std::to_string(r.boundary_edges) + " boundary edges)";
      else if (r.non_manifold_edges > 0) problem = "not manifold (" + std::to_string(r.non_manifold_edges) + " edges)";
      else if (!r.self_intersections.empty())
        problem = "self-intersecting (" + std::to_string(r.self_intersections.size()) + " face pairs)";
      if (!problem.empty() && !allow_open)
        throw FileError(path, problem + ": rasterize needs closed surfaces (--allow-open takes it anyway)");
      if (!problem.empty()) warnings.push_back(path + ": " + problem + ": its voxels are ill-defined");
    }
    std::vector<const geo::Mesh*> pointers;
    for (const auto& m : loaded) pointers.push_back(&m);
    phantom::ImageGrid grid;
    if (sagittal) {
      phantom::SagittalMriOptions mri;
      mri.max_obliquity_deg = obliquity;
      mri.max_voxels = limits.voxels;
      mri.slice_phase = slice_phase;
      Rng rng(seed);
      std::string names;
      for (const auto& m : meshes) names += (names.empty() ? "" : ", ") + m;
      try {
        grid = phantom::sagittal_mri_grid(pointers, mri, rng);
      } catch (const LimitError& e) {
        throw LimitError(names + ": " + e.what(), e.limit());
      } catch (const InputError& e) {
        throw InputError(names + ": " + e.what());
      }
    } else {
      const geo::NiftiInfo info = geo::read_nifti_info(like, limits.nifti());
      grid.dims = {static_cast<int>(info.dim[0]), static_cast<int>(info.dim[1]), static_cast<int>(info.dim[2])};
      grid.voxel_to_world = info.voxel_to_world;
      check_limit(static_cast<double>(info.dim[0]) * info.dim[1] * info.dim[2], limits.voxels, limit_voxels,
                  like + ": its grid holds", "voxels");
    }
    note_activity("rasterising into a " + std::to_string(grid.dims[0]) + " x " + std::to_string(grid.dims[1]) + " x " +
                  std::to_string(grid.dims[2]) + " grid");
    const geo::LabelMap map = phantom::rasterize(pointers, labels, grid, {supersample});
    outputs.write_with(out, [&](const std::string& tmp) { geo::write_label_map(tmp, map); });
    if (!json_path.empty()) {
      Json j = Json::object();
      j["output"] = out;
      j["dims"] = Json::array({map.dims[0], map.dims[1], map.dims[2]});
      j["orientation"] = geo::orientation_code(map.voxel_to_world);
      Json list = Json::array();
      for (std::size_t m = 0; m < loaded.size(); ++m) {
        long long count = 0;
        for (std::int32_t v : map.data) count += v == labels[m];
        Json e = Json::object();
        e["mesh"] = meshes[m];
        e["label"] = labels[m];
        e["mesh_volume_ml"] = geo::signed_volume(loaded[m]) / 1000.0;
        e["mask_volume_ml"] = count * map.voxel_volume() / 1000.0;
        list.push_back(e);
      }
      j["meshes"] = list;
      write_json(outputs, json_path, j);
    }
    outputs.commit();
    for (const auto& w : warnings) std::cerr << "pelvimesh rasterize: warning: " << w << "\n";
    return 0;
  });
}

}  // namespace pm::cli
