// Stretch-minimizing parameterization: Sander, Snyder, Gortler and Hoppe 2001 ("Texture mapping
// progressive meshes") defined the L2 stretch of a map; Yoshizawa, Belyaev and Seidel 2004 ("A fast
// and simple stretch-minimizing mesh parameterization") lower it by re-solving the fixed-boundary
// system with the weights divided by each neighbour's current stretch, w_ij <- w_ij / sigma_j. The
// start is Floater's shape-preserving map; the boundary stays on its circle. The best map seen (by
// L2 stretch) is returned, and the iteration stops once the stretch no longer falls.
#include <algorithm>
#include <cmath>
#include <limits>

#include "unwrap/flatten_util.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr uint32_t kDefaultIterations = 10;

// Sander's L2 stretch of face f (root mean square singular value of the UV -> 3D map) squared;
// +inf for a triangle with non-positive UV area.
double face_stretch_squared(const DiskChart& chart, const UV& uv, uint32_t f) {
  const auto& p = chart.positions();
  const Tri& t = chart.triangles()[f];
  const Vec2d a = uv[t[0]], b = uv[t[1]], c = uv[t[2]];
  const double twice_area = cross(b - a, c - a);
  if (!(twice_area > 0)) return std::numeric_limits<double>::infinity();
  const Vec3d ss = (p[t[0]] * (b.y - c.y) + p[t[1]] * (c.y - a.y) + p[t[2]] * (a.y - b.y)) * (1 / twice_area);
  const Vec3d st = (p[t[0]] * (c.x - b.x) + p[t[1]] * (a.x - c.x) + p[t[2]] * (b.x - a.x)) * (1 / twice_area);
  return 0.5 * (dot(ss, ss) + dot(st, st));
}

// Per-face squared stretch, the chart's L2 stretch (UV area scaled to the 3D area, so 1 is ideal),
// and the per-vertex stretch sigma_v = sqrt(area-weighted mean over its faces).
struct StretchField {
  std::vector<double> vertex;
  double l2 = std::numeric_limits<double>::infinity();
};

StretchField measure_stretch(const DiskChart& chart, const UV& uv) {
  const auto& p = chart.positions();
  StretchField s;
  std::vector<double> num(chart.vertex_count(), 0.0), den(chart.vertex_count(), 0.0);
  double sum = 0, area3 = 0, area_uv = 0;
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    const Tri& t = chart.triangles()[f];
    const double a3 = 0.5 * length(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    if (!(a3 > 0)) continue;
    const double s2 = face_stretch_squared(chart, uv, f);
    if (!std::isfinite(s2)) return s;  // a flipped or degenerate UV triangle: stretch is infinite
    sum += a3 * s2, area3 += a3, area_uv += 0.5 * cross(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]);
    for (uint32_t v : t) num[v] += a3 * s2, den[v] += a3;
  }
  if (!(area3 > 0)) return s;
  s.l2 = std::sqrt(sum / area3 * area_uv / area3);
  s.vertex.resize(chart.vertex_count());
  for (uint32_t v = 0; v < chart.vertex_count(); ++v) s.vertex[v] = den[v] > 0 ? std::sqrt(num[v] / den[v]) : 1.0;
  return s;
}

}  // namespace

UV stretch_minimizing(const DiskChart& chart, uint32_t iterations) {
  if (iterations == 0) iterations = kDefaultIterations;
  const UV boundary = circle_boundary(chart);
  if (boundary.empty()) return {};
  std::vector<EdgeWeight> w = interior_weights(chart, BoundaryWeights::floater);
  UV uv = solve_fixed_boundary(chart, w, boundary, false);
  if (uv.empty()) return {};
  UV best = uv;
  StretchField s = measure_stretch(chart, uv);
  double best_l2 = s.l2;
  for (uint32_t it = 0; it < iterations && !s.vertex.empty(); ++it) {
    for (EdgeWeight& e : w) e.w /= std::max(s.vertex[e.j], 1e-12);
    uv = solve_fixed_boundary(chart, w, boundary, false);
    if (uv.empty()) break;
    s = measure_stretch(chart, uv);
    if (!(s.l2 < best_l2)) break;
    best_l2 = s.l2, best = uv;
  }
  return best;
}

}  // namespace texforge::unwrap_impl
