#include "core/camera.hpp"

#include <cmath>

namespace texforge {

Vec3d world_to_camera(const Camera& c, Vec3d p) {
  const auto& R = c.R;
  return {R[0] * p.x + R[1] * p.y + R[2] * p.z + c.t.x,
          R[3] * p.x + R[4] * p.y + R[5] * p.z + c.t.y,
          R[6] * p.x + R[7] * p.y + R[8] * p.z + c.t.z};
}

Vec3d camera_center(const Camera& c) {
  const auto& R = c.R;
  const Vec3d& t = c.t;
  return {-(R[0] * t.x + R[3] * t.y + R[6] * t.z),
          -(R[1] * t.x + R[4] * t.y + R[7] * t.z),
          -(R[2] * t.x + R[5] * t.y + R[8] * t.z)};
}

Vec3d viewing_direction(const Camera& c) { return {c.R[6], c.R[7], c.R[8]}; }

Vec2d distort(const Camera& c, Vec2d n) {
  const double x = n.x, y = n.y;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  return {x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x),
          y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y};
}

std::optional<Vec2d> undistort(const Camera& c, Vec2d d) {
  // Fixed-point iteration x = (d - tangential(x)) / radial(x), as OpenCV's undistortPoints, with
  // a residual check so a divergent model reports failure instead of a wrong point.
  Vec2d x = d;
  for (int it = 0; it < 50; ++it) {
    const double r2 = x.x * x.x + x.y * x.y;
    const double radial = 1 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
    if (radial <= 0) return std::nullopt;
    const double dx = 2 * c.p1 * x.x * x.y + c.p2 * (r2 + 2 * x.x * x.x);
    const double dy = c.p1 * (r2 + 2 * x.y * x.y) + 2 * c.p2 * x.x * x.y;
    x = {(d.x - dx) / radial, (d.y - dy) / radial};
  }
  const Vec2d back = distort(c, x);
  if (!(std::abs(back.x - d.x) < 1e-9 && std::abs(back.y - d.y) < 1e-9)) return std::nullopt;
  return x;
}

std::optional<Vec2d> project(const Camera& c, Vec3d world) {
  const Vec3d p = world_to_camera(c, world);
  if (!(p.z > 0)) return std::nullopt;
  const Vec2d d = distort(c, {p.x / p.z, p.y / p.z});
  return Vec2d{c.fx * d.x + c.cx, c.fy * d.y + c.cy};
}

std::optional<Vec3d> pixel_ray(const Camera& c, Vec2d px) {
  const auto n = undistort(c, {(px.x - c.cx) / c.fx, (px.y - c.cy) / c.fy});
  if (!n) return std::nullopt;
  const auto& R = c.R;
  // R^T * (x, y, 1)
  const Vec3d d{R[0] * n->x + R[3] * n->y + R[6], R[1] * n->x + R[4] * n->y + R[7], R[2] * n->x + R[5] * n->y + R[8]};
  return normalized(d);
}

}  // namespace texforge
