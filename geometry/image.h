// A 3-D voxel grid with its voxel -> world affine (NIfTI conventions, ../shared/METHOD.md §2).
//
//   dims            nx, ny, nz
//   voxel_to_world  4 x 4 affine taking voxel indices (i, j, k, 1) to world RAS+ mm; voxel
//                   centres sit at integer indices. Any orientation, determinant of either sign.
//   data            nx*ny*nz values, i fastest: index(i, j, k) = i + nx * (j + ny * k)
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

namespace pm::geo {

template <class T>
struct Volume {
  std::array<int, 3> dims{0, 0, 0};
  Eigen::Matrix4d voxel_to_world = Eigen::Matrix4d::Identity();
  std::vector<T> data;

  Volume() = default;
  Volume(std::array<int, 3> d, const Eigen::Matrix4d& affine, T fill = T{})
      : dims(d), voxel_to_world(affine), data(static_cast<std::size_t>(d[0]) * d[1] * d[2], fill) {}

  std::size_t size() const { return data.size(); }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(dims[0]) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims[1]) * k);
  }
  bool contains(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2];
  }
  T& at(int i, int j, int k) { return data[index(i, j, k)]; }
  const T& at(int i, int j, int k) const { return data[index(i, j, k)]; }

  // Length of each voxel axis in mm (column norms of the affine's 3 x 3 part).
  Eigen::Vector3d spacing() const {
    return {voxel_to_world.block<3, 1>(0, 0).norm(), voxel_to_world.block<3, 1>(0, 1).norm(),
            voxel_to_world.block<3, 1>(0, 2).norm()};
  }
  // Volume of one voxel in mm^3 (|det| of the 3 x 3 part).
  double voxel_volume() const { return std::abs(voxel_to_world.topLeftCorner<3, 3>().determinant()); }
  Eigen::Vector3d world(double i, double j, double k) const {
    return (voxel_to_world * Eigen::Vector4d(i, j, k, 1.0)).head<3>();
  }
};

using Mask = Volume<std::uint8_t>;       // 0 outside, 1 inside
using LabelMap = Volume<std::int32_t>;   // integer labels, 0 background
using ScalarField = Volume<float>;       // e.g. a signed distance in mm

}  // namespace pm::geo
