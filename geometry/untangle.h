// Removes self-intersections that an optimiser left in a closed mesh (folds, touching sheets)
// by smoothing only the tangled region, keeping the connectivity (so template correspondence
// survives) and leaving every other vertex where it was.
//
//   mesh  V #V x 3, F #F x 3 (InputError on bad indices, as geo::self_intersections).
// Each round finds the intersecting face pairs (geo::self_intersections), takes the vertices of
// those faces plus `rings + round / 4` rings of neighbours, and moves them `steps` times by the
// uniform Laplacian (v += lambda (mean of the one-ring - v), Jacobi, only region vertices move).
// The region grows with the rounds, so a fold that local smoothing cannot open at first is opened
// over a wider patch. Stops when no pair is left or after max_rounds (then pairs_after > 0 and the
// caller must report the mesh as not FE-ready). Deterministic; no vertex moves when the input has
// no self-intersection.
#pragma once

#include "geometry/mesh.h"

namespace pm::geo {

struct UntangleOptions {
  int max_rounds = 40;
  int rings = 1;        // neighbour rings added around the intersecting faces in the first round
  int steps = 3;        // Laplacian steps per round
  double lambda = 0.5;  // step size in (0, 1]
};

struct UntangleResult {
  Mesh mesh;
  int pairs_before = 0;
  int pairs_after = 0;
  int rounds = 0;
  int moved_vertices = 0;   // distinct vertices moved over all rounds
  double max_displacement = 0;  // largest |v_after - v_before|, units of V
};

UntangleResult untangle(const Mesh& mesh, const UntangleOptions& options = {});

}  // namespace pm::geo
