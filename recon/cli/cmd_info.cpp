// pelvimesh info FILE: what a NIfTI label map or a surface mesh holds, and whether the mesh is
// ready for finite-element meshing.
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>

#include "common/parallel.h"
#include "geometry/io/mesh_io.h"
#include "geometry/io/nifti.h"
#include "geometry/labels.h"
#include "geometry/mesh_checks.h"
#include "geometry/mesh_measures.h"
#include "recon/cli/args.h"
#include "recon/cli/file_kind.h"
#include "recon/cli/limit_args.h"
#include "recon/cli/outputs.h"

namespace pm::cli {

namespace {

std::string fmt(double v, int precision = 6) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", precision, v);
  return buffer;
}

Json nifti_info(const std::string& path, std::ostream& out, const Limits& limits) {
  // One read of the header and the voxels, counted without building the label map: at most twice
  // the size the header declares (geometry/io/nifti.h).
  geo::NiftiInfo info;
  note_activity("reading " + path);
  const std::optional<std::vector<geo::LabelStat>> stats = geo::read_label_stats(path, &info, limits.nifti());
  Json j = Json::object();
  j["file"] = path;
  j["type"] = "nifti";
  j["version"] = info.version;
  j["dims"] = Json::array({info.dim[0], info.dim[1], info.dim[2]});
  const Eigen::Vector3d sp = info.voxel_to_world.topLeftCorner<3, 3>().colwise().norm().transpose();
  j["spacing_mm"] = Json::array({sp.x(), sp.y(), sp.z()});
  j["orientation"] = info.orientation;
  const char* source = info.affine_source == geo::AffineSource::sform   ? "sform"
                       : info.affine_source == geo::AffineSource::qform ? "qform"
                                                                        : "pixdim";
  j["affine_source"] = source;
  Json affine = Json::array();
  for (int r = 0; r < 4; ++r)
    affine.push_back(Json::array({info.voxel_to_world(r, 0), info.voxel_to_world(r, 1), info.voxel_to_world(r, 2),
                                  info.voxel_to_world(r, 3)}));
  j["voxel_to_world"] = affine;
  out << path << ": NIfTI-" << info.version << ", " << info.dim[0] << " x " << info.dim[1] << " x " << info.dim[2]
      << " voxels of " << fmt(sp.x(), 4) << " x " << fmt(sp.y(), 4) << " x " << fmt(sp.z(), 4) << " mm, "
      << info.orientation << " (affine from " << source << ")\n";
  for (int r = 0; r < 3; ++r)
    out << "  [" << fmt(info.voxel_to_world(r, 0)) << ", " << fmt(info.voxel_to_world(r, 1)) << ", "
        << fmt(info.voxel_to_world(r, 2)) << ", " << fmt(info.voxel_to_world(r, 3)) << "]\n";
  Json labels = Json::array();
  if (stats) {
    out << "  labels: " << (stats->empty() ? "none (empty mask)" : "") << "\n";
    for (const auto& s : *stats) {
      out << "    " << s.label << ": " << s.voxels << " voxels, " << fmt(s.volume_ml, 5) << " mL\n";
      Json l = Json::object();
      l["label"] = s.label;
      l["voxels"] = s.voxels;
      l["volume_ml"] = s.volume_ml;
      labels.push_back(l);
    }
  } else {
    out << "  a scalar image (not a label map)\n";
  }
  j["labels"] = labels;
  j["trailing_data"] = info.trailing_data;
  if (info.trailing_data) out << "  note: the file goes on past the voxels the header declares (not read)\n";
  return j;
}

Json mesh_info(const std::string& path, std::ostream& out) {
  const geo::Mesh mesh = geo::read_mesh(path);
  const geo::MeshReport r = geo::check_mesh(mesh);
  const double area = geo::total_area(mesh), volume = geo::signed_volume(mesh);
  out << path << ": " << r.summary() << "\n";
  out << "  area " << fmt(area) << " mm^2, enclosed volume " << fmt(volume / 1000.0) << " mL\n";
  out << "  " << (r.fe_ready() ? "FE-ready" : "NOT FE-ready") << "\n";
  if (!r.self_intersections.empty()) {
    out << "  self-intersecting face pairs:";
    for (std::size_t k = 0; k < std::min<std::size_t>(r.self_intersections.size(), 10); ++k)
      out << " (" << r.self_intersections[k][0] << "," << r.self_intersections[k][1] << ")";
    out << (r.self_intersections.size() > 10 ? " ..." : "") << "\n";
  }
  Json j = Json::object();
  j["file"] = path;
  j["type"] = "mesh";
  j["vertices"] = r.num_vertices;
  j["faces"] = r.num_faces;
  j["edges"] = r.num_edges;
  j["boundary_edges"] = r.boundary_edges;
  j["non_manifold_edges"] = r.non_manifold_edges;
  j["non_manifold_vertices"] = r.non_manifold_vertices;
  j["components"] = r.components;
  j["genus"] = r.genus;
  j["euler_characteristic"] = r.euler_characteristic;
  j["consistently_oriented"] = r.consistently_oriented;
  j["outward"] = r.outward;
  j["degenerate_faces"] = r.degenerate_faces;
  j["duplicate_faces"] = r.duplicate_faces;
  j["self_intersections"] = static_cast<long>(r.self_intersections.size());
  j["area_mm2"] = area;
  j["volume_ml"] = volume / 1000.0;
  j["fe_ready"] = r.fe_ready();
  return j;
}

}  // namespace

int run_info(int argc, char** argv) {
  return run_guarded("info", [&] {
    std::vector<std::string> files;
    std::string json_path;
    bool force = false;
    int threads = 0;
    Limits limits;
    ArgParser args("info", "Describes a NIfTI label map (dims, spacing, orientation, affine, labels with voxel counts\n"
                           "and volumes) or a surface mesh (counts, closed/manifold/genus/orientation, area, volume,\n"
                           "self-intersections).");
    args.positional("FILE", "a .nii/.nii.gz image or a .stl/.obj/.ply/.off/.vtk mesh", &files, 1, -1);
    args.option("json", 0, "FILE", "also write the facts as JSON (an array, one entry per input)", &json_path);
    args.option("threads", 0, "N", "worker threads (0: all cores)", &threads, Range::at_least(0));
    args.flag("force", "replace an existing JSON file", &force);
    limit_options(args, limits, {LimitKind::image});
    if (!args.parse(argc, argv, 2)) return 0;
    OutputSet outputs(overwrite_if(force), files);
    json_output(outputs, json_path, "--json");
    ThreadLimit limit(threads);
    Json all = Json::array();
    for (const auto& f : files) {
      std::ostringstream text;
      switch (file_kind(f)) {
        case FileKind::nifti: all.push_back(nifti_info(f, text, limits)); break;
        case FileKind::mesh: all.push_back(mesh_info(f, text)); break;
        case FileKind::unknown:
          throw FileError(f, "unknown file type (expected .nii, .nii.gz, .stl, .obj, .ply, .off or .vtk)");
      }
      std::cout << text.str();
    }
    write_json(outputs, json_path, all);
    outputs.commit();
    return 0;
  });
}

}  // namespace pm::cli
