// Camera: OpenCV pinhole model with Brown-Conrady distortion.
//
// Conventions: camera x right, y down, z forward; R and t map world to camera
// (X_cam = R * X_world + t). Pixel coordinates put the centre of the top-left pixel at (0.5, 0.5),
// so cx = OpenCV's cx + 0.5. Distortion (k1 k2 p1 p2 k3) acts on normalized coordinates exactly as
// in OpenCV's projectPoints.
#pragma once

#include <array>
#include <optional>

#include "core/math.hpp"

namespace texforge {

struct Camera {
  int width = 0, height = 0;
  double fx = 1, fy = 1, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major world-to-camera rotation
  Vec3d t{0, 0, 0};
};

Vec3d world_to_camera(const Camera& cam, Vec3d world);
Vec3d camera_center(const Camera& cam);              // -R^T t, in world coordinates
Vec3d viewing_direction(const Camera& cam);          // world-space +z axis of the camera

// Normalized image coordinates (x/z, y/z) -> distorted normalized coordinates.
Vec2d distort(const Camera& cam, Vec2d normalized);
// Inverse of distort by fixed-point iteration; nullopt if it does not converge.
std::optional<Vec2d> undistort(const Camera& cam, Vec2d distorted);

// World point -> pixel. nullopt for points at or behind the camera plane.
std::optional<Vec2d> project(const Camera& cam, Vec3d world);
// Pixel -> unit ray direction in world space (through the lens model).
std::optional<Vec3d> pixel_ray(const Camera& cam, Vec2d pixel);

}  // namespace texforge
