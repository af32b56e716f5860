// prepare: mesh clean-up before unwrapping: repair to a two-manifold mesh with its holes filled,
// smoothing that keeps the volume, isotropic remeshing, simplification to a face budget that keeps
// a closed mesh closed, small-component removal; the Hausdorff distance between two meshes (what a clean-up
// moved).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace texforge {

// Taubin's lambda|mu smoothing (Taubin 1995, "A signal processing approach to fair surface
// design"): each iteration is a shrinking Laplacian step (lambda > 0) followed by an inflating one
// (mu < -lambda), a low-pass filter that removes the staircase of a voxel surface without the
// shrinkage of plain Laplacian smoothing. Uniform (umbrella) weights over the one-ring.
// Only positions move; connectivity is unchanged.
struct SmoothOptions {
  int iterations = 10;
  double lambda = 0.5;
  double mu = -0.53;
};
void taubin_smooth(Mesh& mesh, const SmoothOptions& options = {});

// Removes the vertex-connected components with fewer than `min_fraction` of the largest one's
// faces (specks left by noisy silhouettes). Keeps positions and triangles only (plus colours).
// Returns the number of components removed.
uint32_t remove_small_components(Mesh& mesh, double min_fraction);

// Simplification to a face budget with meshoptimizer's edge-collapse simplifier (quadric error,
// positions only), then unused vertices dropped. meshoptimizer does not check the link condition,
// so on thin parts it can leave fins (a face and its twin), pinched vertices and small holes;
// these are repaired (fins removed, pinched fans given their own vertex copy, holes of <= 8 edges
// closed). A mesh that was closed and two-manifold must stay so: when a repaired result is not,
// simplification is retried from the input with budgets 4% smaller (`attempts` times: the face
// count stays within the target), then 15% larger; if none succeeds the input is returned
// unchanged and the report says so. Keeps positions and triangles only.
struct SimplifyOptions {
  uint32_t target_faces = 4500;
  float max_error = 1.0f;   // meshopt target error, relative to the mesh's extent (1 = unbounded)
  int attempts = 6;
};
struct SimplifyReport {
  uint32_t faces_before = 0, faces_after = 0;
  float error = 0;           // meshopt's result error (relative)
  int attempts = 0;
  bool closed_manifold_before = false, closed_manifold_after = false;
  bool simplified = false;   // false: the input was returned (already small, or no valid result)
};
Mesh simplify(const Mesh& mesh, const SimplifyOptions& options = {}, SimplifyReport* report = nullptr);

// True when every edge has exactly two faces with opposite orientation, every vertex is one fan
// and no triangle repeats a vertex (topology/ checks).
bool is_closed_manifold(const Mesh& mesh);

// Repair to a two-manifold mesh (what a scan needs before decimation, unwrapping and baking).
// Steps, each counted in the report: faces with a repeated vertex, zero area (exactly, or below
// `min_area_ratio` of the mean face area) or the same three vertices as an earlier face are
// dropped; unreferenced vertices dropped; non-manifold edges (> 2 faces) are split: the faces
// are glued in pairs (pairs that already share a fan at both ends first, so a sphere keeps its two
// faces and a fin is detached, and two solids touching along an edge both stay closed; then
// consistent orientation, then the flattest continuation), non-manifold vertices (several fans)
// get one vertex copy per fan; faces are
// oriented consistently per component (outward where the component is closed: positive volume);
// components with fewer than `min_component_faces` faces or `min_component_fraction` of the
// largest's faces are dropped; holes with at most `max_hole_edges` edges are filled: small ones
// (<= `flat_hole_edges`) by a minimum-area triangulation, larger ones by CGAL's
// triangulate_refine_and_fair_hole (a fair patch that continues the surface). Holes larger than
// that stay open (counted), as do holes no fill can close without a non-manifold edge (a lone
// triangle's hole). The hole a dropped zero-area sliver leaves is closed by splitting the face
// across its long edge. Keeps positions, triangles, per-vertex colours and per-face segments;
// corner attributes (UV, normals) are dropped (counted). Never throws on a bad mesh; throws
// texforge::Error only when no face is left ("no faces left after repair: ...").
struct RepairOptions {
  double min_area_ratio = 1e-10;     // relative to the mean face area
  uint32_t min_component_faces = 0;  // absolute floor (0 = none)
  double min_component_fraction = 0.0;  // of the largest component's faces (0 = keep all)
  uint32_t max_hole_edges = 1000;    // holes with more boundary edges are left open (0 = no filling)
  // Loops of more than flat_hole_edges edges whose bounding box spans more than this share of the
  // mesh's bounding-box diagonal are the border of an open surface (a facade, a relief): left open
  // and counted as too large.
  double max_hole_span = 0.5;
  uint32_t flat_hole_edges = 8;      // holes up to this size are filled flat (no refinement/fairing)
  bool orient = true;
};
struct RepairStage {
  std::string stage;
  double seconds = 0;
};
struct RepairReport {
  uint32_t vertices_before = 0, faces_before = 0, vertices_after = 0, faces_after = 0;
  uint32_t invalid_faces = 0;           // an index out of range or a non-finite corner (dropped)
  uint32_t degenerate_faces = 0, duplicate_faces = 0, unreferenced_vertices = 0;
  // Non-manifold edges found (> 2 faces; split). Vertices split: every vertex given more than one
  // copy, i.e. pinched (bowtie) vertices and the ends of split non-manifold edges.
  uint32_t nonmanifold_edges = 0, nonmanifold_vertices = 0;
  uint32_t faces_dropped_unresolved = 0;  // on edges still bad after 3 rounds of splitting (rare)
  uint32_t flipped_faces = 0;           // input faces whose orientation was reversed
  uint32_t components_removed = 0, faces_removed_in_components = 0, vertices_removed_in_components = 0;
  uint32_t components_kept = 0;  // components left by the small-component rule (0 when no rule was set)
  uint32_t holes_found = 0, holes_filled_flat = 0, holes_filled_fair = 0, holes_left_open = 0;
  uint32_t holes_filled_refined = 0;    // CGAL's fairing failed: the refined, unfaired patch is kept
  uint32_t holes_closed_by_split = 0;   // the hole of a dropped zero-area sliver: the face across
                                        // its long edge split at its middle vertex
  uint32_t holes_too_large = 0, holes_unfillable = 0;  // the two reasons a hole stays open
  uint32_t faces_added = 0;             // by hole filling (and sliver splits)
  uint32_t dropped_corner_attributes = 0;  // 1 per attribute kind dropped (uv, normal, tangent)
  std::vector<std::string> dropped_attributes;  // their names, plus "chart" for face_chart
  bool manifold = false;                // of the result: no non-manifold edge/vertex, none misoriented
  bool closed_manifold = false;         // ... and no boundary
  uint32_t boundary_loops_after = 0;
  std::vector<RepairStage> times;       // per stage
  double seconds = 0;
};
Mesh repair(const Mesh& mesh, const RepairOptions& options = {}, RepairReport* report = nullptr);

// Isotropic remeshing with CGAL Polygon Mesh Processing's isotropic_remeshing (Botsch & Kobbelt
// 2004, "A remeshing approach to multiresolution modeling"): each iteration splits edges longer
// than 4/3 of the target edge length, collapses those shorter than 4/5 of it, flips edges towards
// valence 6, relaxes the vertices tangentially and projects them back onto the input surface. The
// result has near-equilateral triangles of about the target edge length: a uniform mesh for
// quadric decimation, unwrapping and baking. The target is `target_edge_length` (absolute), or,
// when that is 0, derived from `target_faces`: for a total area A and n faces,
// edge = 1.1 sqrt(4 A / (sqrt(3) n)) (n equilateral triangles of edge sqrt(4 A / (sqrt(3) n))
// cover A; CGAL's edges settle mostly below the target, which gave about 21% more faces than n
// on spheres, hence the factor 1.1 = sqrt(1.21)). The count is approximate, not a budget. With `protect_border` (the default) border edges are CGAL
// constraints (protect_constraints on edge_is_constrained_map = border edges): border edges longer
// than 4/3 of the target are first split at their midpoints, then no border edge is split,
// collapsed or flipped and no border vertex moves, so every input border vertex is in the output at
// exactly its input position; without it the border may be split and collapsed, its vertices
// still on the input border polyline. The input must be two-manifold and consistently oriented
// (run repair first): a non-manifold edge or vertex, a misoriented edge or a face repeating a
// vertex throws texforge::Error naming the first defect, as does an empty mesh, a mesh of zero area
// or neither target given. Per-vertex colours are transferred by nearest vertex: each output
// vertex takes the colour of the nearest corner of the closest input triangle (CGAL AABB tree);
// with `transfer_colors` false they are dropped. face_segment is transferred the same way (the
// segment of the input triangle closest to each face's centroid). Corner attributes (uv, normal,
// tangent) and face_chart are dropped; segments, materials and textures are kept. Connectivity
// is new; the vertex order is CGAL's.
struct RemeshOptions {
  double target_edge_length = 0;  // absolute (mesh units); 0: derived from target_faces
  uint32_t target_faces = 0;      // used when target_edge_length is 0
  int iterations = 3;
  bool protect_border = true;
  bool transfer_colors = true;
};
struct RemeshReport {
  uint32_t faces_before = 0, faces_after = 0, vertices_before = 0, vertices_after = 0;
  double target_edge_length = 0;  // used (given, or derived from target_faces)
  double mean_edge_length = 0;    // of the result (mean over half-edges)
  uint32_t border_edges_split = 0;  // border sub-edges the protect_border pre-split added
  bool colors_transferred = false;
  double seconds = 0;
};
Mesh isotropic_remesh(const Mesh& mesh, const RemeshOptions& options, RemeshReport* report = nullptr);

// Two-sided Hausdorff distance, approximated by dense deterministic surface sampling: every
// referenced vertex of one mesh plus `samples` area-weighted points (stratified over the
// cumulative area, barycentrics from the R2 low-discrepancy sequence) are measured against the
// other mesh's exact closest point (CGAL AABB tree; zero-area triangles of the target are left
// out). Means are over the area-weighted samples only, so they estimate the mean surface
// distance. Throws texforge::Error when either mesh has no face of positive area.
struct HausdorffOptions {
  uint32_t samples = 0;  // area-weighted samples per mesh; 0: one per two faces, at least 20,000, at most 1,000,000
};
struct HausdorffResult {
  double max_a_to_b = 0, max_b_to_a = 0;    // largest distance from a sample of one to the other
  double mean_a_to_b = 0, mean_b_to_a = 0;
  double hausdorff = 0;                     // max of both
  uint32_t samples_a = 0, samples_b = 0;    // points measured (vertices + area samples)
  double seconds = 0;
};
HausdorffResult hausdorff_distance(const Mesh& a, const Mesh& b, const HausdorffOptions& options = {});

// Adaptive, crack-free subdivision: in each pass every face that `split(a, b, c)` (its corner
// positions) asks for gets its longest edge marked; then every face is re-triangulated by the
// number of its marked edges (1: bisected, 2: three triangles, the quad cut along its shorter
// diagonal, 3: four), so a marked edge is split on both of its sides and no T-junction appears
// (longest-edge bisection, Rivara-style). Passes stop when no face asks, after `max_levels`
// passes, or when the face count would pass `max_faces`. New vertices sit at edge midpoints,
// moved by Phong tessellation (Boubekeur & Alexa 2008: the average of the midpoint's projections
// onto the two end vertices' tangent planes, blended by `smooth`; 0 = flat), so the original
// vertices stay where they are (landmarks stay valid) and a coarse curved surface gets rounder.
// Kept: per-vertex colours (averaged), corner UVs and normals (interpolated per face corner, shared
// across an edge unless it is a seam of that attribute), face segments and charts; tangents are
// dropped. Closed two-manifold in, closed two-manifold out.
struct SubdivideOptions {
  int max_levels = 6;
  uint32_t max_faces = 2'000'000;
  float smooth = 0.75f;     // Phong tessellation shape factor in [0, 1]
};
struct SubdivideReport {
  uint32_t faces_before = 0, faces_after = 0, vertices_before = 0, vertices_after = 0;
  int passes = 0;           // passes that split something
  uint32_t still_large = 0; // faces `split` still asks for at the end (level or face limit)
};
Mesh subdivide_adaptive(const Mesh& mesh, const std::function<bool(const Vec3f&, const Vec3f&, const Vec3f&)>& split,
                        const SubdivideOptions& options = {}, SubdivideReport* report = nullptr);

}  // namespace texforge
