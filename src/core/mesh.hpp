// Mesh: the plain-data triangle mesh every stage reads and writes.
//
// Positions and triangles are always present. Every other attribute is optional (empty vector).
// Per-corner attributes (uv, normal, tangent) have their own index triples, one per triangle, as
// OBJ does, so a UV seam or a crease is exact: corner c of triangle f uses
// `uv.values[uv.index[f][c]]`. Per-vertex colours are indexed like positions.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.hpp"

namespace texforge {

using Tri = std::array<uint32_t, 3>;

// Values plus one index triple per triangle. Either both are empty or index.size() equals the
// triangle count and every index is < values.size().
template <typename T>
struct CornerAttribute {
  std::vector<T> values;
  std::vector<Tri> index;
  bool empty() const { return index.empty(); }
  const T& at(size_t face, int corner) const { return values[index[face][corner]]; }
};

// An image a material refers to: a file on disk (`path`, already resolved against the mesh file's
// folder) or encoded bytes embedded in the mesh file (`data`, e.g. a PNG inside a GLB).
struct Texture {
  std::string path;            // resolved path on disk; empty when only `data` is set
  std::string uri;             // the name as written in the source file (for messages, rewriting)
  std::string mime_type;       // "image/png", "image/jpeg", ... when known
  std::vector<uint8_t> data;   // encoded file bytes when embedded; empty otherwise
};

// A surface description. Texture slots index Mesh::textures; -1 means none.
struct Material {
  std::string name;
  Vec4f base_color{1.f, 1.f, 1.f, 1.f};  // OBJ Kd / glTF baseColorFactor, as stored
  int32_t base_color_texture = -1;        // map_Kd, ImageTexture, baseColorTexture
  int32_t normal_texture = -1;            // norm / map_Bump with a normal map, normalTexture
  int32_t bump_texture = -1;              // bump / map_Bump (height)
  int32_t occlusion_texture = -1;         // map_ao, occlusionTexture
};

// A user group of faces (OBJ g/o + usemtl, PLY face label, glTF primitive, VRML Shape).
struct Segment {
  std::string name;
  int32_t material = -1;  // index into Mesh::materials, -1 for none
};

struct Mesh {
  std::vector<Vec3f> positions;
  std::vector<Tri> triangles;          // counter-clockwise seen from outside

  CornerAttribute<Vec2f> uv;           // OBJ convention: origin bottom-left, v up
  CornerAttribute<Vec3f> normal;
  CornerAttribute<Vec4f> tangent;      // xyz + handedness in w, as glTF TANGENT
  std::vector<Vec4f> colors;           // per vertex RGBA in [0,1], sRGB-encoded as stored

  std::vector<int32_t> face_segment;   // per triangle, index into segments (or empty)
  std::vector<Segment> segments;
  std::vector<int32_t> face_chart;     // per triangle UV chart id (or empty)

  std::vector<Material> materials;
  std::vector<Texture> textures;

  size_t vertex_count() const { return positions.size(); }
  size_t triangle_count() const { return triangles.size(); }
};

// Throws texforge::Error (naming `source`) if any index is out of range, any attribute array has
// the wrong length, or a position is not finite. Readers call it before returning.
void validate(const Mesh& mesh, const std::string& source = {});

// Axis-aligned bounds of the positions; {+inf, -inf} for an empty mesh.
struct Bounds {
  Vec3f min, max;
};
Bounds bounds(const Mesh& mesh);

// Area of triangle f in 3D (double precision).
double triangle_area(const Mesh& mesh, size_t f);

}  // namespace texforge
