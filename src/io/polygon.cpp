#include "io/polygon.hpp"

#include <cmath>

namespace texforge::io::detail {
namespace {

using P2 = Vec2<double>;

double orient(P2 a, P2 b, P2 c) { return cross(b - a, c - a); }

bool inside_triangle(P2 p, P2 a, P2 b, P2 c) {
  // Closed triangle test for a counter-clockwise triangle.
  return orient(a, b, p) >= 0 && orient(b, c, p) >= 0 && orient(c, a, p) >= 0;
}

}  // namespace

// Ear clipping on a doubly linked ring, with a queue of ears. Only reflex corners can lie inside a
// candidate ear of a simple polygon, so only they are tested, and clipping an ear changes only
// its two neighbours' status: a convex polygon costs O(n), a simple one O(n * reflex corners).
// When no ear is left (self-intersecting or degenerate input) the next corner is clipped anyway.
// The work is bounded: after `budget` point tests the remaining corners are clipped in ring
// order. Either way the result is n-2 triangles covering the corners (exact if what remains is
// convex), found in bounded time whatever the input.
void triangulate_polygon(const Vec3f* v, uint32_t n, std::vector<std::array<uint32_t, 3>>& out,
                         std::vector<uint32_t>& ring) {
  if (n < 3) return;
  if (n == 3) {
    out.push_back({0, 1, 2});
    return;
  }
  // Newell normal: robust plane direction for non-planar and non-convex polygons.
  Vec3d normal{0, 0, 0};
  for (uint32_t i = 0; i < n; ++i) {
    const Vec3d a = to_double(v[i]), b = to_double(v[(i + 1) % n]);
    normal.x += (a.y - b.y) * (a.z + b.z);
    normal.y += (a.z - b.z) * (a.x + b.x);
    normal.z += (a.x - b.x) * (a.y + b.y);
  }
  // Project onto the plane of the dominant axis, keeping the orientation counter-clockwise.
  int axis = 2;
  if (std::abs(normal.x) >= std::abs(normal.y) && std::abs(normal.x) >= std::abs(normal.z)) axis = 0;
  else if (std::abs(normal.y) >= std::abs(normal.z)) axis = 1;
  const int u = (axis + 1) % 3, w = (axis + 2) % 3;
  const double sign = normal[axis] < 0 ? -1.0 : 1.0;
  auto p2 = [&](uint32_t i) { return P2{double(v[i][u]), sign * double(v[i][w])}; };

  // Scratch: next, prev, flags (n each), the reflex-corner list (n: a corner is listed once),
  // the ear queue (3n: n initially, then at most two pushes per clip).
  ring.assign(size_t(n) * 7, 0);
  uint32_t* next = ring.data();
  uint32_t* prev = next + n;
  uint32_t* flags = prev + n;
  uint32_t* reflex = flags + n;
  uint32_t* queue = reflex + n;
  enum : uint32_t { removed = 1, is_reflex = 2, listed = 4, is_ear = 8 };
  uint32_t reflex_count = 0, q_head = 0, q_tail = 0;
  for (uint32_t i = 0; i < n; ++i) {
    next[i] = i + 1 == n ? 0 : i + 1;
    prev[i] = i == 0 ? n - 1 : i - 1;
  }
  uint64_t budget = (uint64_t(1) << 20) + uint64_t(n) * 32;
  auto update_reflex = [&](uint32_t i) {
    const bool r = orient(p2(prev[i]), p2(i), p2(next[i])) <= 0;
    flags[i] = r ? flags[i] | is_reflex : flags[i] & ~uint32_t(is_reflex);
    if (r && !(flags[i] & listed)) {
      flags[i] |= listed;
      reflex[reflex_count++] = i;
    }
  };
  auto update_ear = [&](uint32_t ic) {
    const uint32_t ip = prev[ic], in = next[ic];
    bool ear = !(flags[ic] & is_reflex);
    if (ear) {
      const P2 a = p2(ip), b = p2(ic), c = p2(in);
      for (uint32_t k = 0; k < reflex_count && ear; ++k) {
        const uint32_t q = reflex[k];
        if ((flags[q] & (removed | is_reflex)) != is_reflex || q == ip || q == in) continue;
        if (budget) --budget;
        const P2 pq = p2(q);
        if (pq == a || pq == b || pq == c) continue;  // repeated positions (hole bridges)
        if (inside_triangle(pq, a, b, c)) ear = false;
      }
    }
    const bool was = flags[ic] & is_ear;
    flags[ic] = ear ? flags[ic] | is_ear : flags[ic] & ~uint32_t(is_ear);
    if (ear && !was) queue[q_tail++] = ic;
  };
  for (uint32_t i = 0; i < n; ++i) update_reflex(i);
  for (uint32_t i = 0; i < n && budget; ++i) update_ear(i);

  uint32_t m = n, cur = 0;
  while (m > 3) {
    if (budget) {
      // Next ear from the queue (skipping stale entries), else any corner.
      while (q_head < q_tail && (flags[queue[q_head]] & (removed | is_ear)) != is_ear) ++q_head;
      if (q_head < q_tail) cur = queue[q_head++];
    }
    const uint32_t ip = prev[cur], in = next[cur];
    out.push_back({ip, cur, in});
    flags[cur] = (flags[cur] | removed) & ~uint32_t(is_ear);
    next[ip] = in;
    prev[in] = ip;
    --m;
    cur = in;
    if (budget) {
      update_reflex(ip);
      update_reflex(in);
      update_ear(ip);
      update_ear(in);
    }
  }
  out.push_back({prev[cur], cur, next[cur]});
}

}  // namespace texforge::io::detail
