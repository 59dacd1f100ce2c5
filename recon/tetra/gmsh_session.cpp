// Gmsh session: see gmsh_session.h. The only file that includes gmsh.h.
#include "recon/tetra/gmsh_session.h"

#include <gmsh.h>

#include <Eigen/Geometry>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>

#include "common/error.h"

namespace pm::tetra {

namespace {

std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}

// Whether Gmsh is initialised; only read or written under gmsh_mutex().
bool& gmsh_initialised() {
  static bool initialised = false;
  return initialised;
}

void initialise_once() {
  if (gmsh_initialised()) return;
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh_initialised() = true;
}

// After a failed run Gmsh keeps internal state that makes the next meshing produce nothing
// (observed with 4.8.4), so it is finalised and initialised again on next use.
void reset_after_failure() {
  gmsh::finalize();
  gmsh_initialised() = false;
}

// The error lines of Gmsh's log, joined, for the reason of a failure.
std::string logged_errors(const std::vector<std::string>& log) {
  std::string out;
  for (const auto& line : log) {
    if (line.rfind("Error", 0) != 0) continue;
    std::string text = line.substr(std::min(line.find(':') + 1, line.size()));
    while (!text.empty() && text.front() == ' ') text.erase(text.begin());
    if (text.empty() || text.find("----") != std::string::npos || out.find(text) != std::string::npos) continue;
    out += (out.empty() ? "" : "; ") + text;
  }
  return out;
}

// Runs `body` under the mutex in a fresh model; maps Gmsh's std::string errors to InputError.
void run_in_model(const std::string& what, bool verbose, const std::function<void()>& body) {
  std::lock_guard<std::mutex> lock(gmsh_mutex());
  initialise_once();
  gmsh::option::setNumber("General.Terminal", verbose ? 1 : 0);
  gmsh::logger::start();
  std::string failure;
  try {
    gmsh::clear();
    gmsh::model::add("pelvimesh");
    body();
  } catch (const std::string& e) {
    failure = e;
  } catch (...) {
    std::vector<std::string> log;
    gmsh::logger::get(log);
    gmsh::logger::stop();
    gmsh::clear();
    reset_after_failure();
    throw;
  }
  std::vector<std::string> log;
  gmsh::logger::get(log);
  gmsh::logger::stop();
  gmsh::clear();
  const std::string logged = logged_errors(log);
  if (!failure.empty() || !logged.empty()) {
    reset_after_failure();
    std::string reason = logged.empty() ? failure : logged;
    if (reason.empty()) reason = "unknown error";
    throw InputError("gmsh: " + what + ": " + reason);
  }
}

// A temporary path next to `path` with the same extension (Gmsh picks the format by it).
std::string temp_sibling(const std::string& path, const std::string& extension) {
  static int counter = 0;
  std::ostringstream s;
  s << path << ".tmp-" << ::getpid() << "-" << counter++ << extension;
  return s.str();
}

// Nodes of all surfaces, each surface a discrete surface entity (tag s + 1).
void add_surfaces(const std::vector<geo::Mesh>& surfaces) {
  std::size_t node_base = 0, element_base = 0;
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    const geo::Mesh& m = surfaces[s];
    const int tag = static_cast<int>(s) + 1;
    gmsh::model::addDiscreteEntity(2, tag);
    std::vector<std::size_t> node_tags(m.V.rows());
    std::vector<double> coords(3 * m.V.rows());
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
      node_tags[i] = node_base + i + 1;
      for (int k = 0; k < 3; ++k) coords[3 * i + k] = m.V(i, k);
    }
    gmsh::model::mesh::addNodes(2, tag, node_tags, coords);
    std::vector<std::size_t> element_tags(m.F.rows()), element_nodes(3 * m.F.rows());
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      element_tags[f] = element_base + f + 1;
      for (int k = 0; k < 3; ++k) element_nodes[3 * f + k] = node_base + m.F(f, k) + 1;
    }
    gmsh::model::mesh::addElementsByType(tag, 2, element_tags, element_nodes);
    node_base += m.V.rows();
    element_base += m.F.rows();
  }
}

// Positively oriented copy of tet (a, b, c, d).
void orient(const geo::MatX3d& V, Eigen::Ref<MatX4i::RowXpr> t) {
  const Eigen::Vector3d p = V.row(t(0)), a = V.row(t(1)).transpose() - p, b = V.row(t(2)).transpose() - p,
                        c = V.row(t(3)).transpose() - p;
  if (a.dot(b.cross(c)) < 0) std::swap(t(2), t(3));
}

void check_mesh_options(const GmshMeshOptions& options) {
  if (options.algorithm_3d != 1 && options.algorithm_3d != 10)
    throw InputError("tetrahedralize: algorithm must be 1 (Delaunay) or 10 (HXT)");
  if (!(options.element_size >= 0.0)) throw InputError("tetrahedralize: element size must be >= 0");
  if (options.max_delaunay_iterations < 0) throw InputError("tetrahedralize: the Delaunay iteration cap must be >= 0");
  if (!(options.optimize_threshold >= 0.0 && options.optimize_threshold <= 1.0) || options.extra_passes < 0)
    throw InputError("tetrahedralize: optimise threshold must be in [0, 1] and extra passes >= 0");
}

// One surface's volume in a fresh model.
TetMesh mesh_one(const geo::Mesh& surface, const GmshMeshOptions& options) {
  TetMesh out;
  run_in_model("tetrahedralize", options.verbose, [&] {
    add_surfaces({surface});
    const int loop = gmsh::model::geo::addSurfaceLoop({1});
    const int volume = gmsh::model::geo::addVolume({loop});
    gmsh::model::geo::synchronize();
    gmsh::option::setNumber("Mesh.Algorithm3D", options.algorithm_3d);
    if (options.element_size > 0.0) gmsh::option::setNumber("Mesh.MeshSizeMax", options.element_size);
    else gmsh::option::setNumber("Mesh.MeshSizeMax", 1e22);
    gmsh::option::setNumber("Mesh.Optimize", options.optimize ? 1 : 0);
    gmsh::option::setNumber("Mesh.OptimizeThreshold", options.optimize_threshold);
    gmsh::option::setNumber("Mesh.MaxIterDelaunay3D", options.max_delaunay_iterations);
    gmsh::model::mesh::generate(3);
    for (int pass = 0; pass < options.extra_passes; ++pass) {
      gmsh::model::mesh::optimize("", false, 1);
      gmsh::model::mesh::optimize("Relocate3D", false, 1);
    }

    std::vector<std::size_t> node_tags;
    std::vector<double> coords, parametric;
    gmsh::model::mesh::getNodes(node_tags, coords, parametric, -1, -1, true, false);
    std::vector<std::size_t> order(node_tags.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return node_tags[a] < node_tags[b]; });
    // Unique tags, ascending -> row index.
    std::vector<std::size_t> sorted_tags;
    std::vector<double> xyz;
    for (std::size_t i : order) {
      if (!sorted_tags.empty() && sorted_tags.back() == node_tags[i]) continue;
      sorted_tags.push_back(node_tags[i]);
      for (int k = 0; k < 3; ++k) xyz.push_back(coords[3 * i + k]);
    }
    out.V.resize(static_cast<Eigen::Index>(sorted_tags.size()), 3);
    for (std::size_t i = 0; i < sorted_tags.size(); ++i)
      for (int k = 0; k < 3; ++k) out.V(i, k) = xyz[3 * i + k];
    auto row = [&](std::size_t tag) {
      const auto it = std::lower_bound(sorted_tags.begin(), sorted_tags.end(), tag);
      PELVIMESH_ASSERT(it != sorted_tags.end() && *it == tag);
      return static_cast<int>(it - sorted_tags.begin());
    };
    std::vector<std::size_t> element_tags, element_nodes;
    gmsh::model::mesh::getElementsByType(4, element_tags, element_nodes, volume);
    out.T.resize(static_cast<Eigen::Index>(element_tags.size()), 4);
    for (Eigen::Index t = 0; t < out.T.rows(); ++t) {
      for (int k = 0; k < 4; ++k) out.T(t, k) = row(element_nodes[4 * t + k]);
      orient(out.V, out.T.row(t));
    }
    out.region.assign(static_cast<std::size_t>(out.T.rows()), 0);
  });
  if (out.T.rows() == 0) throw InputError("gmsh: tetrahedralize: no tetrahedron was generated");
  return out;
}

}  // namespace

std::vector<TetMesh> gmsh_mesh_each(const std::vector<geo::Mesh>& surfaces, const GmshMeshOptions& options) {
  if (surfaces.empty()) throw InputError("tetrahedralize: no surface given");
  check_mesh_options(options);
  std::vector<TetMesh> out(surfaces.size());
  for (std::size_t s = 0; s < surfaces.size(); ++s) out[s] = mesh_one(surfaces[s], options);
  return out;
}

TetMesh gmsh_mesh_volumes(const std::vector<geo::Mesh>& surfaces, const GmshMeshOptions& options) {
  return merge_regions(gmsh_mesh_each(surfaces, options));
}

namespace {

// The mesh as one discrete volume per region (tags r + 1), all nodes on volume 1.
void add_tet_model(const TetMesh& mesh) {
  const int regions = mesh.region.empty() ? 1 : *std::max_element(mesh.region.begin(), mesh.region.end()) + 1;
  for (int r = 0; r < regions; ++r) gmsh::model::addDiscreteEntity(3, r + 1);
  std::vector<std::size_t> node_tags(mesh.V.rows());
  std::vector<double> coords(3 * mesh.V.rows());
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    node_tags[i] = i + 1;
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = mesh.V(i, k);
  }
  gmsh::model::mesh::addNodes(3, 1, node_tags, coords);
  for (int r = 0; r < regions; ++r) {
    std::vector<std::size_t> element_tags, element_nodes;
    for (Eigen::Index t = 0; t < mesh.T.rows(); ++t) {
      if (!mesh.region.empty() && mesh.region[t] != r) continue;
      element_tags.push_back(t + 1);
      for (int k = 0; k < 4; ++k) element_nodes.push_back(mesh.T(t, k) + 1);
    }
    gmsh::model::mesh::addElementsByType(r + 1, 4, element_tags, element_nodes);
    gmsh::model::addPhysicalGroup(3, {r + 1}, r + 1);
    const std::string name = static_cast<std::size_t>(r) < mesh.region_names.size() ? mesh.region_names[r]
                                                                                    : "organ_" + std::to_string(r + 1);
    gmsh::model::setPhysicalName(3, r + 1, name);
  }
}

void rename_or_throw(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) {
    std::filesystem::remove(from, ec);
    throw FileError(to, "cannot write (rename failed)");
  }
}

}  // namespace

void gmsh_write_msh(const TetMesh& mesh, const std::string& path, int version, bool verbose) {
  if (version != 41 && version != 22) throw InputError("msh version must be 4.1 or 2.2");
  const std::string tmp = temp_sibling(path, ".msh");
  try {
    run_in_model("write " + path, verbose, [&] {
      add_tet_model(mesh);
      gmsh::option::setNumber("Mesh.MshFileVersion", version == 41 ? 4.1 : 2.2);
      gmsh::option::setNumber("Mesh.SaveAll", 0);
      gmsh::write(tmp);
    });
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  rename_or_throw(tmp, path);
}

std::vector<double> gmsh_reference_quality(const TetMesh& mesh, const std::string& measure) {
  if (measure != "SICN" && measure != "SIGE" && measure != "Gamma")
    throw InputError("gmsh quality: measure must be SICN, SIGE or Gamma");
  const std::string tmp = temp_sibling((std::filesystem::temp_directory_path() / "pelvimesh_quality").string(), ".pos");
  run_in_model("quality", false, [&] {
    add_tet_model(mesh);
    for (const char* m : {"Elementary", "Element", "SICN", "SIGE", "Gamma", "Eta", "Disto"})
      gmsh::option::setNumber(std::string("Print.Post") + m, 0);
    gmsh::option::setNumber("Print.Post" + measure, 1);
    gmsh::write(tmp);
  });
  std::ifstream in(tmp);
  std::stringstream buffer;
  buffer << in.rdbuf();
  in.close();
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  // Lines "SS(x1,...,z4){q,q,q,q};": one value per element, in the entity order written (region
  // by region, each in mesh order).
  std::vector<double> values_in_file;
  const std::string text = buffer.str();
  std::size_t pos = 0;
  while ((pos = text.find("SS(", pos)) != std::string::npos) {
    const std::size_t brace = text.find('{', pos);
    if (brace == std::string::npos) break;
    values_in_file.push_back(std::strtod(text.c_str() + brace + 1, nullptr));
    pos = brace;
  }
  if (values_in_file.size() != static_cast<std::size_t>(mesh.T.rows()))
    throw InputError("gmsh quality: expected " + std::to_string(mesh.T.rows()) + " values, read " +
                     std::to_string(values_in_file.size()));
  std::vector<double> out(values_in_file.size());
  const int regions = mesh.region.empty() ? 1 : *std::max_element(mesh.region.begin(), mesh.region.end()) + 1;
  std::size_t next = 0;
  for (int r = 0; r < regions; ++r)
    for (Eigen::Index t = 0; t < mesh.T.rows(); ++t)
      if (mesh.region.empty() || mesh.region[t] == r) out[t] = values_in_file[next++];
  return out;
}

}  // namespace pm::tetra
