// Projections: orthographic onto a plane (a given axis, or the area-weighted best-fit plane) and
// central from an eye point. The plane's normal is turned to agree with the chart's mean face
// normal, so a chart that faces the normal keeps its counter-clockwise winding in UV. A projection
// can fold a curved chart; unwrap() checks for that.
#include <cmath>

#include <Eigen/Eigenvalues>

#include "unwrap/flatten_util.hpp"

namespace texforge::unwrap_impl {
namespace {

// Sum of the faces' area vectors (twice the area-weighted mean normal, unnormalized).
Vec3d area_vector(const DiskChart& chart) {
  const auto& p = chart.positions();
  Vec3d m{0, 0, 0};
  for (const Tri& t : chart.triangles()) m = m + cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
  return m;
}

// Area-weighted centroid (vertex mean when the area is zero).
Vec3d centroid(const DiskChart& chart) {
  const auto& p = chart.positions();
  Vec3d c{0, 0, 0};
  double total = 0;
  for (const Tri& t : chart.triangles()) {
    const double a = length(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    c = c + (p[t[0]] + p[t[1]] + p[t[2]]) * (a / 3);
    total += a;
  }
  if (total > 0) return c * (1 / total);
  c = {0, 0, 0};
  for (const Vec3d& q : p) c = c + q;
  return c * (1.0 / double(p.size()));
}

// Normal of the area-weighted least-squares plane: the eigenvector of the smallest eigenvalue of
// the surface's second-moment matrix about its centroid (exact per-triangle moments).
Vec3d best_fit_normal(const DiskChart& chart, Vec3d c) {
  const auto& p = chart.positions();
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const Tri& t : chart.triangles()) {
    const double a = 0.5 * length(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    Eigen::Vector3d d[3], s = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) d[k] = {p[t[k]].x - c.x, p[t[k]].y - c.y, p[t[k]].z - c.z}, s += d[k];
    Eigen::Matrix3d tm = s * s.transpose();
    for (int k = 0; k < 3; ++k) tm += d[k] * d[k].transpose();
    m += (a / 12) * tm;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
  const Eigen::Vector3d n = es.eigenvectors().col(0);
  return {n.x(), n.y(), n.z()};
}

// Unit normal turned toward the chart's mean face normal; zero when `n` is zero or not finite.
Vec3d oriented(const DiskChart& chart, Vec3d n) {
  n = normalized(n);
  if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z) || !(dot(n, n) > 0.5)) return {0, 0, 0};
  return dot(n, area_vector(chart)) < 0 ? n * -1.0 : n;
}

// In-plane coordinates of q - origin in the right-handed frame (t1, t2, n).
struct PlaneFrame {
  Vec3d origin, t1, t2;
  Vec2d operator()(Vec3d q) const { return {dot(q - origin, t1), dot(q - origin, t2)}; }
};

PlaneFrame plane_frame(Vec3d origin, Vec3d n) {
  const Vec3d helper = std::abs(n.x) < 0.6 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const Vec3d t1 = normalized(cross(helper, n));
  return {origin, t1, cross(n, t1)};
}

}  // namespace

UV planar(const DiskChart& chart, Vec3d axis) {
  const Vec3d c = centroid(chart);
  const bool best_fit = axis.x == 0 && axis.y == 0 && axis.z == 0;
  const Vec3d n = oriented(chart, best_fit ? best_fit_normal(chart, c) : axis);
  if (dot(n, n) == 0) return {};
  const PlaneFrame frame = plane_frame(c, n);
  UV uv(chart.vertex_count());
  for (uint32_t v = 0; v < chart.vertex_count(); ++v) uv[v] = frame(chart.positions()[v]);
  return is_finite_uv(chart, uv) ? uv : UV{};
}

UV perspective(const DiskChart& chart, Vec3d eye) {
  const Vec3d c = centroid(chart);
  const double dist = length(c - eye);
  if (!(dist > 0) || !std::isfinite(dist)) return {};
  const Vec3d dir = (c - eye) * (1 / dist);
  const Vec3d n = oriented(chart, dir);
  if (dot(n, n) == 0) return {};
  const PlaneFrame frame = plane_frame(c, n);
  UV uv(chart.vertex_count());
  for (uint32_t v = 0; v < chart.vertex_count(); ++v) {
    const Vec3d r = chart.positions()[v] - eye;
    const double depth = dot(r, dir);
    if (!(depth > 1e-9 * dist)) return {};  // at or behind the eye: no projection onto the plane
    uv[v] = frame(eye + r * (dist / depth));
  }
  return is_finite_uv(chart, uv) ? uv : UV{};
}

}  // namespace texforge::unwrap_impl
