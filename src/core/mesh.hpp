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

// How a texture is sampled (glTF sampler). 0 means "not given" for the filters (the viewer picks).
struct Sampler {
  int32_t mag_filter = 0;      // 9728 NEAREST, 9729 LINEAR, 0 unset
  int32_t min_filter = 0;      // 9728..9987 (glTF/GL codes), 0 unset
  int32_t wrap_s = 10497;      // 33071 CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT, 10497 REPEAT
  int32_t wrap_t = 10497;
  bool is_default() const { return mag_filter == 0 && min_filter == 0 && wrap_s == 10497 && wrap_t == 10497; }
  bool operator==(const Sampler&) const = default;
};

// KHR_texture_transform of a texture reference (glTF's uv convention: origin top-left).
struct TextureTransform {
  Vec2f offset{0.f, 0.f};
  float rotation = 0.f;        // radians
  Vec2f scale{1.f, 1.f};
  int32_t tex_coord = -1;      // the extension's texCoord override, -1 none
  bool is_identity() const {
    return offset.x == 0.f && offset.y == 0.f && rotation == 0.f && scale.x == 1.f && scale.y == 1.f && tex_coord < 0;
  }
  bool operator==(const TextureTransform&) const = default;
};

// An image a material refers to: a file on disk (`path`, already resolved against the mesh file's
// folder) or encoded bytes embedded in the mesh file (`data`, e.g. a PNG inside a GLB), with how
// it is sampled. Two textures may hold the same image (different samplers or transforms):
// writers embed such an image once.
struct Texture {
  std::string path;            // resolved path on disk; empty when only `data` is set
  std::string uri;             // the name as written in the source file (for messages, rewriting)
  std::string mime_type;       // "image/png", "image/jpeg", ... when known
  std::vector<uint8_t> data;   // encoded file bytes when embedded; empty otherwise
  Sampler sampler;
  TextureTransform transform;
};

enum class AlphaMode : uint8_t { opaque, mask, blend };  // glTF alphaMode

// A surface description: glTF's metallic-roughness model (OBJ/MTL, PLY and VRML fill what they
// have). Texture slots index Mesh::textures; -1 means none. Defaults are those of an OBJ-sourced
// asset (a dielectric, fully rough surface), not glTF's (metallic 1); the glTF reader sets what the
// file says.
struct Material {
  std::string name;
  Vec4f base_color{1.f, 1.f, 1.f, 1.f};  // OBJ Kd / glTF baseColorFactor, as stored
  int32_t base_color_texture = -1;        // map_Kd, ImageTexture, baseColorTexture
  int32_t normal_texture = -1;            // norm / map_Bump with a normal map, normalTexture
  int32_t bump_texture = -1;              // bump / map_Bump (height)
  int32_t occlusion_texture = -1;         // map_ao, occlusionTexture
  float metallic = 0.f;                   // MTL Pm / metallicFactor
  float roughness = 1.f;                  // MTL Pr / roughnessFactor
  int32_t metallic_roughness_texture = -1;  // glTF packing: roughness in G, metallic in B
  Vec3f emissive{0.f, 0.f, 0.f};          // MTL Ke / emissiveFactor (each <= 1)
  float emissive_strength = 1.f;          // KHR_materials_emissive_strength
  int32_t emissive_texture = -1;          // map_Ke / emissiveTexture
  float normal_scale = 1.f;               // normalTexture.scale
  float occlusion_strength = 1.f;         // occlusionTexture.strength
  AlphaMode alpha_mode = AlphaMode::opaque;
  float alpha_cutoff = 0.5f;              // for AlphaMode::mask
  bool double_sided = false;
  bool unlit = false;  // KHR_materials_unlit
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
