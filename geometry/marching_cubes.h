// Marching cubes: a welded, closed, 2-manifold, outward-oriented triangle surface of a voxel
// volume, in world mm.
//
// Variant: classic cube cells with a case table generated at startup from one consistent
// face rule instead of a literal (and, in the classic form, inconsistent) 256-case table.
//   * On every cube face, the crossings are joined by segments; on an ambiguous face (two inside
//     corners on one diagonal, two outside on the other) the two inside corners are always cut
//     off separately. Neighbouring cells see the same face, apply the same rule and so produce
//     the same segments: the surface has no cracks. In digital-topology terms the inside is
//     6-connected and the outside 18-connected, so the number of closed shells is
//     #inside 6-components + #outside 18-components - 1.
//   * The segments of one cell form closed loops on the cube's boundary (each crossed edge has
//     exactly two segment neighbours); each loop is triangulated as a fan whose diagonals never
//     join two crossings on one cube face, so no edge can be made twice by two cells.
//   * Every crossed grid edge gets exactly one vertex, so the output is welded by construction;
//     every mesh edge lies in exactly two triangles and every vertex has a disc neighbourhood.
// Why not marching tetrahedra (also always manifold): it puts vertices on face and body diagonals
// too, giving about twice the vertices and triangles and a direction-dependent surface; this
// variant keeps the classic MC output size and shape and costs the same per cell.
//
// Conventions
//   Inside is value < iso (signed-distance convention: negative inside). A sample equal to iso is
//   outside. The volume is conceptually padded with one layer of outside samples, so a region
//   touching the border still gives a closed surface; a vertex on an edge to a padding sample sits
//   at the edge midpoint (the border voxel's face).
//   Vertex position: linear interpolation along the edge in voxel index space, with the edge
//   parameter clamped to [1e-3, 1 - 1e-3] so that vertices never coincide with a sample (no
//   zero-area triangles when iso equals a sample value), then mapped through voxel_to_world.
//   For masks (mask != 0 is inside) every vertex sits at its edge midpoint (iso 0.5).
//   Output: V #V x 3 (mm), F #F x 3, counter-clockwise seen from outside (outward normals in world
//   space; the winding is flipped when det(voxel_to_world) < 0).
//   Deterministic: vertices and faces ordered by z-slab and then in scan order, whatever the
//   number of threads. An empty or full-of-outside volume gives an empty mesh.
// Throws pm::InputError if dims are negative, data.size() does not match dims, iso is not finite
// or the affine's 3 x 3 part is singular.
#pragma once

#include "geometry/image.h"
#include "geometry/mesh.h"

namespace pm::geo {

// Iso-surface {field == iso}, inside = field < iso.
Mesh marching_cubes(const ScalarField& field, float iso);

// Boundary between voxels with mask != 0 and the others (and the padding).
Mesh marching_cubes(const Mask& mask);

}  // namespace pm::geo
