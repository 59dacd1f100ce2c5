// Contacts between the closed surfaces of different organs of one patient: do they cross, is one
// inside the other, and a local repair that pulls crossing parts apart.
//
//   a, b  closed, outward, self-intersection-free surfaces in the same frame (world mm)
// crossing pairs: (face of a, face of b) whose closed triangles intersect (touching counts, as in
// self_intersection.h); only faces inside the overlap of the two bounding boxes are tested.
// contained: no pair crosses and a vertex of one surface is inside the other (winding number).
//
// separate_surfaces moves, round after round, the vertices of crossing faces and the vertices of
// each surface that lie inside the other inwards along their own vertex normals (by `step_mm`,
// growing by half a step each round), then relaxes the moved patch by one Laplacian step so no
// spike is left, until nothing crosses or `max_rounds` is reached. Only those patches move (the
// connectivity never changes); a move that would make either surface self-intersect is undone
// and the round retried at half the step. Contained surfaces are not moved (reported instead).
#pragma once

#include <array>
#include <vector>

#include "geometry/mesh.h"

namespace pm::geo {

struct SurfaceContact {
  std::vector<std::array<int, 2>> crossing;  // (face of a, face of b), sorted
  bool a_inside_b = false, b_inside_a = false;
  bool touching() const { return !crossing.empty() || a_inside_b || b_inside_a; }
};

SurfaceContact surface_contact(const Mesh& a, const Mesh& b);

struct SeparationOptions {
  double step_mm = 0.05;
  int max_rounds = 60;
};

struct SeparationResult {
  int crossing_before = 0, crossing_after = 0;
  int rounds = 0;
  int moved_vertices = 0;     // distinct vertices of a and b that moved
  double max_move_mm = 0;     // largest total move of one vertex
};

// Separates a and b in place (see above). Throws InputError for faces out of range.
SeparationResult separate_surfaces(Mesh& a, Mesh& b, const SeparationOptions& options = {});

}  // namespace pm::geo
