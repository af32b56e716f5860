// Exact 2D predicates (CGAL's filtered exact kernel behind a plain interface), for the tests that
// decide validity: flipped triangles and crossing boundary edges. Internal to unwrap/.
#pragma once

#include "core/math.hpp"

namespace texforge::unwrap_impl {

// Sign of the signed area of (a, b, c): +1 counter-clockwise, -1 clockwise, 0 collinear. Exact.
int orient2d(Vec2d a, Vec2d b, Vec2d c);

// Whether closed segments [a,b] and [c,d] share a point. Exact.
bool segments_intersect(Vec2d a, Vec2d b, Vec2d c, Vec2d d);

}  // namespace texforge::unwrap_impl
