// Internal: triangulation of one planar-ish polygon face, shared by every reader that accepts
// polygons (OBJ, PLY, OFF, VRML). Correct for non-convex simple polygons (ear clipping in the
// polygon's best-fit plane, Newell normal); degenerate or self-intersecting input still yields
// n-2 triangles covering the corners, never a crash.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/math.hpp"

namespace texforge::io::detail {

// `corners` are the polygon's positions in order. Appends n-2 triangles of local corner indices
// (0..n-1) to `out`, with the polygon's winding. `scratch` avoids allocation across calls.
void triangulate_polygon(const Vec3f* corners, uint32_t n, std::vector<std::array<uint32_t, 3>>& out,
                         std::vector<uint32_t>& scratch);

}  // namespace texforge::io::detail
