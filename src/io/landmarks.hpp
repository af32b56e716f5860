// Landmark files for single-photo texturing: 3D <-> pixel correspondences, JSON.
//   { "landmarks": [ { "vertex": 12, "pixel": [x, y] },          // a mesh vertex index
//                    { "point": [X, Y, Z], "pixel": [x, y] } ],   // or any 3D point
//     "pixel_centers": "half" }   // "half" (default: texforge's, the centre of the top-left
//                                 // pixel at (0.5, 0.5)) or "integer" (OpenCV's: at (0, 0))
// Pixels are returned in texforge's convention. Errors name the file and the element.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/math.hpp"

namespace texforge::io {

struct LandmarkEntry {
  int64_t vertex = -1;  // >= 0: a vertex index (point unset); -1: `point` holds the 3D point
  Vec3d point{0, 0, 0};
  Vec2d pixel{0, 0};
};

std::vector<LandmarkEntry> parse_landmarks(std::string_view json, const std::string& name);
std::vector<LandmarkEntry> read_landmarks(const std::string& path);

}  // namespace texforge::io
