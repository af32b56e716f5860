// Pieces shared by the flattening methods: per-triangle local frames, pins, edge weights, the
// fixed-boundary solve and the exact flip count. Internal to unwrap/; plain data only (no Eigen),
// so the unit tests can call the pieces directly.
#pragma once

#include <utility>
#include <vector>

#include "unwrap/flatten.hpp"

namespace texforge::unwrap_impl {

// One off-diagonal weight of a vertex-by-vertex operator: row i, column j (i != j).
struct EdgeWeight {
  uint32_t i, j;
  double w;
};

// Triangle f laid out isometrically in its own orthonormal 2D frame that keeps the surface's
// orientation: q[0] = (0,0), q[1] on +x, q[2] above the x axis. False for a degenerate triangle.
bool triangle_layout(const DiskChart& chart, uint32_t f, Vec2d q[3]);

// Gradients g[k] of the three barycentric functions of triangle f in that frame, and its area.
// False for a degenerate triangle.
bool triangle_gradients(const DiskChart& chart, uint32_t f, double g[3][2], double& area);

// Two boundary vertices far apart (the pins of LSCM and DCP): the boundary vertex farthest from
// the first boundary vertex, then the one farthest from that. Equal when the boundary is a point.
std::pair<uint32_t, uint32_t> far_boundary_pair(const DiskChart& chart);

// Cotangent weights (cot alpha + cot beta) / 2 of every edge, both directions (i->j and j->i), one
// entry per face side (an interior edge appears twice per direction; sum duplicates). Exact
// cotangents from each triangle's layout (large but finite on slivers, as LSCM's gradients are);
// degenerate triangles are skipped, as lscm() skips them. Weights can be negative (obtuse angles).
std::vector<EdgeWeight> cotangent_weights(const DiskChart& chart);

// Boundary vertices on a circle, counter-clockwise in walking order, spaced by 3D arc length, with
// radius sqrt(area / pi) so the disk's area equals the chart's 3D area. Interior entries are 0.
// Empty when the boundary has zero length or the chart zero area.
UV circle_boundary(const DiskChart& chart);

// Weights of the rows of the interior vertices (boundary vertices have no rows):
// uniform 1 per edge (Tutte), cotangent (harmonic), Floater's shape-preserving mean of barycentric
// coordinates over the one-ring's polar layout (1997), mean value tan(a/2)+tan(b/2) / |e| (2003).
std::vector<EdgeWeight> interior_weights(const DiskChart& chart, BoundaryWeights weights);

// Interior UVs with sum_j w_ij (u_i - u_j) = 0 for every interior i, boundary UVs taken from
// `boundary_uv` (which has vertex_count() entries; interior entries are ignored). `symmetric` says
// the weights are symmetric and the system SPD (CHOLMOD); otherwise sparse LU. Empty on failure.
UV solve_fixed_boundary(const DiskChart& chart, const std::vector<EdgeWeight>& weights, const UV& boundary_uv,
                        bool symmetric);

// Triangles whose UV orientation is not strictly counter-clockwise (exact orient2d <= 0).
uint32_t count_flipped(const DiskChart& chart, const UV& uv);

// Whether uv has one finite entry per chart vertex.
bool is_finite_uv(const DiskChart& chart, const UV& uv);

}  // namespace texforge::unwrap_impl
