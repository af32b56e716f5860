// Shared helpers for the unit tests: paths to real data, temporary folders, tiny meshes.
#pragma once

#include <filesystem>
#include <string>

#include "core/error.hpp"
#include "core/mesh.hpp"

namespace texforge::test {

// ../shared/data/<rel>, or "" when the shared data is absent (fresh user clone).
std::string shared_data(const std::string& rel);
// A fresh empty folder under the system temp dir, removed by nobody (CTest runs are short-lived).
std::filesystem::path temp_dir(const std::string& name);
// The message `f` throws as texforge::Error, or "no error" when it returns normally.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
// Unit cube as 12 triangles, outward-facing, 8 vertices.
Mesh cube();
// Icosphere: an icosahedron subdivided `level` times, projected onto the sphere of radius r
// (outward-facing, 20 * 4^level triangles).
Mesh icosphere(int level, float r = 1.f);
// An off-origin icosphere (level 2, radius 2) with spherical UVs in [0,1], normals and a
// texture_side^2 checker texture (PNG) on one material: the optimize / compressed-GLB fixture.
Mesh textured_sphere(int texture_side);

}  // namespace texforge::test

#define TEXFORGE_REQUIRE_SHARED(var, rel)                                   \
  const std::string var = ::texforge::test::shared_data(rel);               \
  if (var.empty()) GTEST_SKIP() << "../shared/data/" << rel << " not present"
