#include "unwrap/predicates.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace texforge::unwrap_impl {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_2 P(Vec2d v) { return {v.x, v.y}; }
}  // namespace

int orient2d(Vec2d a, Vec2d b, Vec2d c) {
  switch (CGAL::orientation(P(a), P(b), P(c))) {
    case CGAL::LEFT_TURN: return 1;
    case CGAL::RIGHT_TURN: return -1;
    default: return 0;
  }
}

bool segments_intersect(Vec2d a, Vec2d b, Vec2d c, Vec2d d) {
  return CGAL::do_intersect(K::Segment_2(P(a), P(b)), K::Segment_2(P(c), P(d)));
}

}  // namespace texforge::unwrap_impl
