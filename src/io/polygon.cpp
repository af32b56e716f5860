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

  ring.resize(n);
  for (uint32_t i = 0; i < n; ++i) ring[i] = i;
  uint32_t m = n;
  uint32_t i = 0, misses = 0;
  while (m > 3) {
    const uint32_t ip = ring[(i + m - 1) % m], ic = ring[i % m], in = ring[(i + 1) % m];
    const P2 a = p2(ip), b = p2(ic), c = p2(in);
    bool ear = orient(a, b, c) > 0;
    for (uint32_t k = 0; ear && k < m; ++k) {
      const uint32_t q = ring[k];
      if (q == ip || q == ic || q == in) continue;
      const P2 pq = p2(q);
      if (pq == a || pq == b || pq == c) continue;  // repeated positions (hole bridges)
      if (inside_triangle(pq, a, b, c)) ear = false;
    }
    // After a full round without an ear the polygon is degenerate or self-intersecting: clip
    // anyway so the loop always terminates with n-2 triangles.
    if (ear || misses >= m) {
      out.push_back({ip, ic, in});
      ring.erase(ring.begin() + (i % m));
      --m;
      misses = 0;
      i = i % m;
    } else {
      ++misses;
      i = (i + 1) % m;
    }
  }
  out.push_back({ring[0], ring[1], ring[2]});
}

}  // namespace texforge::io::detail
