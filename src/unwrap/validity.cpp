#include "unwrap/validity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "unwrap/predicates.hpp"

namespace texforge::unwrap_impl {
namespace {

double uv_angle(Vec2d a, Vec2d b, Vec2d c) {  // angle at a in triangle (a, b, c)
  const Vec2d u = b - a, v = c - a;
  return std::atan2(std::abs(cross(u, v)), u.x * v.x + u.y * v.y);
}

// Boundary polygon simple? Uniform grid over the boundary's bounding box; every pair of
// non-adjacent edges sharing a cell is tested exactly; adjacent edges only for folding back.
bool boundary_crosses(const DiskChart& chart, const UV& uv) {
  const auto& b = chart.boundary();
  const size_t m = b.size();
  Vec2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2d hi{-lo.x, -lo.y};
  for (uint32_t v : b) {
    lo.x = std::min(lo.x, uv[v].x), lo.y = std::min(lo.y, uv[v].y);
    hi.x = std::max(hi.x, uv[v].x), hi.y = std::max(hi.y, uv[v].y);
  }
  for (size_t i = 0; i < m; ++i) {  // adjacent edges (a,b),(b,c) folding back onto each other
    const Vec2d a = uv[b[i]], p = uv[b[(i + 1) % m]], c = uv[b[(i + 2) % m]];
    if (orient2d(a, p, c) == 0 && (p.x - a.x) * (c.x - p.x) + (p.y - a.y) * (c.y - p.y) <= 0) return true;
  }
  if (m < 4) return false;
  const int cells = std::max(1, int(std::sqrt(double(m))));
  const double wx = std::max(hi.x - lo.x, 1e-300) / cells, wy = std::max(hi.y - lo.y, 1e-300) / cells;
  auto cell = [&](double x, double lo_, double w) { return std::clamp(int((x - lo_) / w), 0, cells - 1); };
  std::vector<std::vector<uint32_t>> grid(size_t(cells) * cells);
  for (size_t i = 0; i < m; ++i) {
    const Vec2d p = uv[b[i]], q = uv[b[(i + 1) % m]];
    const int x0 = cell(std::min(p.x, q.x), lo.x, wx), x1 = cell(std::max(p.x, q.x), lo.x, wx);
    const int y0 = cell(std::min(p.y, q.y), lo.y, wy), y1 = cell(std::max(p.y, q.y), lo.y, wy);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) grid[size_t(y) * cells + x].push_back(uint32_t(i));
  }
  for (const auto& list : grid) {
    for (size_t s = 0; s < list.size(); ++s) {
      for (size_t t = s + 1; t < list.size(); ++t) {
        const size_t i = list[s], j = list[t];
        const size_t d = (j + m - i) % m;
        if (d == 1 || d == m - 1) continue;  // adjacent: share a vertex by construction
        if (segments_intersect(uv[b[i]], uv[b[(i + 1) % m]], uv[b[j]], uv[b[(j + 1) % m]])) return true;
      }
    }
  }
  return false;
}

}  // namespace

ChartCheck check_chart(const DiskChart& chart, const UV& uv) {
  ChartCheck r;
  if (uv.size() != chart.vertex_count()) {
    r.finite = false;
    return r;
  }
  for (const Vec2d& p : uv)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      r.finite = false;
      return r;
    }
  std::vector<double> angle_sum(chart.vertex_count(), 0.0);
  for (const Tri& t : chart.triangles()) {
    if (orient2d(uv[t[0]], uv[t[1]], uv[t[2]]) <= 0) ++r.flipped;
    for (int c = 0; c < 3; ++c) angle_sum[t[c]] += uv_angle(uv[t[c]], uv[t[(c + 1) % 3]], uv[t[(c + 2) % 3]]);
  }
  if (r.flipped) return r;
  constexpr double two_pi = 2 * std::numbers::pi;
  for (uint32_t v = 0; v < chart.vertex_count(); ++v) {
    // Without flips an interior sum is a multiple of 2*pi; anything near 4*pi or more is a wrap.
    const double limit = chart.on_boundary(v) ? two_pi : 3 * std::numbers::pi;
    if (angle_sum[v] >= limit) r.wrapped = true;
  }
  if (!r.wrapped) r.boundary_crosses = boundary_crosses(chart, uv);
  return r;
}

double l2_stretch(const DiskChart& chart, const UV& uv) {
  if (uv.size() != chart.vertex_count()) return std::numeric_limits<double>::infinity();  // a failed method
  const auto& p = chart.positions();
  double area3 = 0, area_uv = 0;
  for (const Tri& t : chart.triangles()) {
    area3 += 0.5 * length(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    area_uv += 0.5 * std::abs(cross(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]));
  }
  if (!(area_uv > 0) || !(area3 > 0) || !std::isfinite(area_uv)) return std::numeric_limits<double>::infinity();
  const double s2 = area3 / area_uv;  // squared scale applied to UV
  double sum = 0, wsum = 0;
  for (const Tri& t : chart.triangles()) {
    const Vec3d q0 = p[t[0]], q1 = p[t[1]], q2 = p[t[2]];
    const Vec2d a = uv[t[0]], b = uv[t[1]], c = uv[t[2]];
    const double A = 0.5 * cross(b - a, c - a);  // UV signed area (unscaled)
    const double w = 0.5 * length(cross(q1 - q0, q2 - q0));
    if (w <= 0) continue;
    if (A == 0) return std::numeric_limits<double>::infinity();
    // Ss = dq/ds, St = dq/dt of the map UV -> 3D.
    const Vec3d Ss = (q0 * (b.y - c.y) + q1 * (c.y - a.y) + q2 * (a.y - b.y)) * (1 / (2 * A));
    const Vec3d St = (q0 * (c.x - b.x) + q1 * (a.x - c.x) + q2 * (b.x - a.x)) * (1 / (2 * A));
    sum += w * (dot(Ss, Ss) + dot(St, St)) / 2;
    wsum += w;
  }
  // UV scaled by sqrt(s2) divides the Jacobian of UV->3D by sqrt(s2).
  return wsum > 0 ? std::sqrt(sum / wsum / s2) : 1.0;
}

double angle_rms_deg(const DiskChart& chart, const UV& uv) {
  if (uv.size() != chart.vertex_count()) return std::numeric_limits<double>::infinity();
  const std::vector<double> a3 = corner_angles(chart);
  double sum = 0;
  size_t k = 0;
  for (const Tri& t : chart.triangles()) {
    for (int c = 0; c < 3; ++c, ++k) {
      const double d = uv_angle(uv[t[c]], uv[t[(c + 1) % 3]], uv[t[(c + 2) % 3]]) - a3[k];
      sum += d * d;
    }
  }
  return k ? std::sqrt(sum / double(k)) * 180 / std::numbers::pi : 0.0;
}

void normalize_area(const DiskChart& chart, UV& uv) {
  if (uv.size() != chart.vertex_count()) return;
  double area_uv = 0;
  for (const Tri& t : chart.triangles()) area_uv += 0.5 * std::abs(cross(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]));
  if (!(area_uv > 0) || !std::isfinite(area_uv)) return;
  const double s = std::sqrt(chart.area() / area_uv);
  for (Vec2d& p : uv) p = p * s;
}

}  // namespace texforge::unwrap_impl
