// Shading frames on a Mesh: smooth vertex normals and MikkTSpace tangents.
//
// Both are plain functions that overwrite one corner attribute. The tangents follow Morten
// Mikkelsen's MikkTSpace (the reference `genTangSpaceDefault`, which Blender, three.js, Babylon and
// the glTF sample viewer use), so a tangent-space normal map baked against them decodes correctly
// in those viewers.
#pragma once

#include "core/mesh.hpp"

namespace texforge {

// Smooth normals: for each position index, the sum of the unit normals of the faces using it,
// each weighted by the face's angle at that corner (in double). Degenerate faces (zero area)
// contribute nothing. A position that no valid face uses, or whose sum cancels to zero, gets the
// first valid face normal around it, else the first valid face normal of the mesh, else (0,0,1).
// Writes mesh.normal with one value per position and `index == mesh.triangles`.
void compute_normals(Mesh& mesh);

// Smooth normals split at creases, as a corner attribute (the mesh is not changed): corners of
// faces around one position value (positions are welded by value, so duplicated vertices still
// smooth) share a normal when the faces are joined, around that position, by a chain of shared
// edges whose dihedral angle (between the face normals) is at most `crease_degrees`. Each shared
// normal is the angle-weighted sum of its faces' unit normals (as compute_normals). A fan that
// sums to zero, or a degenerate face's corner, gets its own face normal (or the first valid one
// around it, else (0,0,1)). UV seams do not split (writers that de-index corners split there).
// Edges used by more than two faces join only the faces that meet the angle test pairwise.
CornerAttribute<Vec3f> crease_normals(const Mesh& mesh, double crease_degrees = 60.0);

// MikkTSpace tangents into mesh.tangent: xyz a unit tangent, w = +1 or -1 so that the bitangent
// is B = w * cross(N, T). Requires mesh.uv and mesh.normal (throws texforge::Error otherwise);
// the mesh must otherwise satisfy validate().
//
// As the reference does: corners are welded into vertices when their position, normal and uv
// *values* are equal; each face gets dP/du and dP/dv from its uv derivatives and an orientation
// (the sign of its uv area); around each vertex, faces joined by shared edges and of the same
// orientation form a group (so mirrored uv islands and seams get separate tangents); a group's
// tangent is the corner-angle-weighted sum of the face dP/du projected onto the plane of the
// vertex normal, normalized, and w is +1 for orientation-preserving groups, -1 for mirrored ones
// (the reference takes w from the uv orientation, not from the summed dP/dv; the two agree
// wherever N is on the side the faces' winding says).
// Faces with zero uv area join the first group that reaches them and add nothing; faces with
// coincident positions copy the tangent of another corner of their vertex.
//
// Differences from the reference, all on input it has no answer for: where it would output a
// zero or default (1,0,0) tangent (degenerate uvs everywhere around a corner, dP/du parallel to
// N, non-finite values) we output a unit vector perpendicular to N with w = +1. Normals are used
// as the glTF writer exports them (normalized when their squared length is off 1 by > 1e-4).
// Around a vertex with more than 64 faces in one group, the reference's split of a group into
// sub-groups with exactly opposite tangents is skipped (it never triggers on sane uvs).
//
// The tangent values are one per (vertex group); mesh.tangent.index says which corners share one.
// Serial: hashing, counting sorts and small local sorts, no O(n^2) step; bench/tangents.sh times
// it: ~1 s of CPU per million triangles on the shared dev VM, about half of it first-touch page
// faults of its temporaries (~0.55 s when the heap is warm); the rest is mostly cache misses.
void compute_tangents(Mesh& mesh);

}  // namespace texforge
