#include "unwrap/flatten_util.hpp"

#include <cmath>

#include "unwrap/predicates.hpp"

namespace texforge::unwrap_impl {

bool triangle_layout(const DiskChart& chart, uint32_t f, Vec2d q[3]) {
  const auto& p = chart.positions();
  const Tri& t = chart.triangles()[f];
  const Vec3d e1 = p[t[1]] - p[t[0]], e2 = p[t[2]] - p[t[0]];
  const double l1 = length(e1);
  const double twice_area = length(cross(e1, e2));
  if (!(l1 > 0) || !(twice_area > 0) || !std::isfinite(twice_area)) return false;
  q[0] = {0, 0};
  q[1] = {l1, 0};
  q[2] = {dot(e1, e2) / l1, twice_area / l1};
  return true;
}

bool triangle_gradients(const DiskChart& chart, uint32_t f, double g[3][2], double& area) {
  Vec2d q[3];
  if (!triangle_layout(chart, f, q)) return false;
  const double twice_area = q[1].x * q[2].y;
  for (int k = 0; k < 3; ++k) {
    const Vec2d a = q[(k + 1) % 3], b = q[(k + 2) % 3];
    g[k][0] = -(b.y - a.y) / twice_area;
    g[k][1] = (b.x - a.x) / twice_area;
  }
  area = 0.5 * twice_area;
  return true;
}

std::pair<uint32_t, uint32_t> far_boundary_pair(const DiskChart& chart) {
  const auto& p = chart.positions();
  const auto& b = chart.boundary();
  auto farthest = [&](uint32_t from) {
    uint32_t best = b[0];
    double bd = -1;
    for (uint32_t v : b) {
      const Vec3d d = p[v] - p[from];
      const double dd = dot(d, d);
      if (dd > bd) bd = dd, best = v;
    }
    return best;
  };
  const uint32_t a = farthest(b[0]);
  return {a, farthest(a)};
}

std::vector<EdgeWeight> cotangent_weights(const DiskChart& chart) {
  std::vector<EdgeWeight> out;
  out.reserve(6 * size_t(chart.face_count()));
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    Vec2d q[3];
    if (!triangle_layout(chart, f, q)) continue;
    const Tri& t = chart.triangles()[f];
    for (int c = 0; c < 3; ++c) {
      // The corner's angle is opposite the edge between the other two corners.
      const Vec2d e1 = q[(c + 1) % 3] - q[c], e2 = q[(c + 2) % 3] - q[c];
      const double w = 0.5 * (e1.x * e2.x + e1.y * e2.y) / cross(e1, e2);
      if (!std::isfinite(w)) continue;
      const uint32_t a = t[(c + 1) % 3], b = t[(c + 2) % 3];
      out.push_back({a, b, w});
      out.push_back({b, a, w});
    }
  }
  return out;
}

uint32_t count_flipped(const DiskChart& chart, const UV& uv) {
  uint32_t n = 0;
  for (const Tri& t : chart.triangles())
    if (orient2d(uv[t[0]], uv[t[1]], uv[t[2]]) <= 0) ++n;
  return n;
}

bool is_finite_uv(const DiskChart& chart, const UV& uv) {
  if (uv.size() != chart.vertex_count()) return false;
  for (const Vec2d& q : uv)
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) return false;
  return true;
}

}  // namespace texforge::unwrap_impl
