// Per-tetrahedron quality measures of Gmsh (METHOD.md §5, paper Table 3), by our own code.
//
// For a tet (p1, p2, p3, p4), J = [p2-p1, p3-p1, p4-p1]:
//   SICN   signed inverse condition number of J W^-1 (W: the regular unit tet); 1 regular,
//          0 flat, < 0 inverted.
//   SIGE   signed inverse gradient error (METHOD.md formula); 1 regular, < 0 inverted.
//   gamma  3 x inscribed / circumscribed radius, 1 for the regular tet; the formula is even in
//          det J, so gamma >= 0 also for inverted tets.
// Degenerate (zero-volume) tets give 0 for all three.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "common/json.h"
#include "recon/tetra/tet_mesh.h"

namespace pm::tetra {

struct TetQuality {
  double sicn = 0.0, sige = 0.0, gamma = 0.0;
};

TetQuality tet_quality(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                       const Eigen::Vector3d& p4);
// tet_quality(...).sicn alone (the same computation, for the inner loops of tet_improve.h).
double tet_sicn(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                const Eigen::Vector3d& p4);

// One measure over a mesh: lowest element, mean of the 10 worst (all when fewer), mean,
// histogram of 10 equal bins over [-1, 1] (values outside are clamped into the end bins).
struct QualityStats {
  double min = 0.0;
  int argmin = -1;
  double mean_worst10 = 0.0;
  double mean = 0.0;
  std::array<int, 10> histogram{};
};

struct QualityReport {
  int num_tets = 0;
  int num_nodes = 0;
  int inverted = 0;  // SICN < 0
  QualityStats sicn, sige, gamma;
};

// Per-tet values in tet order; parallel, deterministic.
std::vector<TetQuality> tet_qualities(const TetMesh& mesh);
QualityStats quality_stats(const std::vector<double>& values);
QualityReport quality_report(const TetMesh& mesh);

Json to_json(const QualityReport& report);
// What surface preparation and tet improvement did (tet_mesh.h TetraLog).
Json to_json(const TetraLog& log);

}  // namespace pm::tetra
