#include "recon/phantom/rasterize.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "common/error.h"
#include "geometry/inside.h"

namespace pm::phantom {

std::vector<int> parse_label_list(const std::string& text, const std::string& what) {
  std::vector<int> labels;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const bool digits = !item.empty() && item.size() <= 5 && item.find_first_not_of("0123456789") == std::string::npos;
    const int v = digits ? std::stoi(item) : 0;
    if (v < 1 || v > 32767) throw InputError(what + ": expected comma-separated labels in [1, 32767], got '" + text + "'");
    labels.push_back(v);
    start = comma + 1;
  }
  return labels;
}

geo::LabelMap rasterize(const std::vector<const geo::Mesh*>& meshes, const std::vector<int>& labels,
                        const ImageGrid& grid, const RasterizeOptions& options) {
  if (meshes.size() != labels.size()) throw InputError("rasterize: one label per mesh expected");
  for (int l : labels)
    if (l <= 0) throw InputError("rasterize: labels must be > 0");
  const auto& d = grid.dims;
  if (d[0] < 1 || d[1] < 1 || d[2] < 1) throw InputError("rasterize: dims must be >= 1");
  geo::LabelMap out(d, grid.voxel_to_world, 0);
  const Eigen::Matrix3d A_inv = grid.voxel_to_world.topLeftCorner<3, 3>().inverse();
  const Eigen::Vector3d t = grid.voxel_to_world.block<3, 1>(0, 3);
  // Later meshes first, so that earlier ones overwrite them.
  for (std::size_t m = meshes.size(); m-- > 0;) {
    const geo::Mesh& mesh = *meshes[m];
    if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw InputError("rasterize: empty mesh");
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
      const Eigen::Vector3d u = A_inv * (mesh.V.row(v).transpose() - t);
      lo = lo.cwiseMin(u);
      hi = hi.cwiseMax(u);
    }
    std::array<int, 3> o{}, n{};
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      const double l = std::max(std::floor(lo[a]) - 1.0, 0.0), h = std::min(std::ceil(hi[a]) + 1.0, d[a] - 1.0);
      if (l > h) empty = true;
      o[a] = static_cast<int>(l);
      n[a] = empty ? 0 : static_cast<int>(h) - o[a] + 1;
    }
    if (empty) continue;
    Eigen::Matrix4d sub = grid.voxel_to_world;
    sub.block<3, 1>(0, 3) = grid.voxel_to_world.topLeftCorner<3, 3>() * Eigen::Vector3d(o[0], o[1], o[2]) + t;
    const geo::Mask mask = geo::voxelize(mesh, n, sub, {options.supersample});
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i)
          if (mask.at(i, j, k)) out.at(o[0] + i, o[1] + j, o[2] + k) = labels[m];
  }
  return out;
}

}  // namespace pm::phantom
