// Bake: transfer a high-poly mesh's detail into texture maps on a low-poly mesh's UV atlas.
//
// For every texel the low-poly atlas covers, a ray leaves the low-poly surface along its
// interpolated normal in both directions (or, with a cage, runs from the cage surface through the
// low-poly point); the hit nearest to the low-poly surface wins. Maps are computed from that hit:
// tangent/object-space normals, ambient occlusion, height, position, curvature, thickness and
// colour (the high-poly's base-colour texture through its own UVs, or its vertex colours).
// Every map is dilated into the gutters (each background texel takes the value of the nearest
// covered texel) so bilinear filtering and mipmaps never show the background at seams.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"

namespace texforge {

enum class BakeMap : uint8_t { normal, object_normal, ao, height, position, curvature, thickness, color };

std::optional<BakeMap> parse_bake_map(std::string_view name);  // "normal", "object-normal", "ao", ...
std::string_view bake_map_name(BakeMap map);
std::vector<std::string_view> bake_map_names();

enum class NormalConvention : uint8_t { opengl, directx };  // +Y (glTF, Blender) or -Y (DirectX, Unreal)

struct BakeOptions {
  int width = 1024, height = 1024;
  std::vector<BakeMap> maps{BakeMap::normal};
  float ray_distance = 0.f;     // max distance low -> high along the normal; 0 = 1% of the low bbox diagonal
  const Mesh* cage = nullptr;   // optional cage: same triangles and vertex order as the low-poly mesh
  int samples = 1;              // sub-texel rays per texel: 1, 4, 9, 16, ... (a square grid)
  int ao_rays = 64;             // cosine-weighted occlusion rays per sample
  float ao_distance = 0.f;      // occlusion ray length; 0 = 10% of the high bbox diagonal
  float thickness_distance = 0.f;  // inward ray length for thickness; 0 = the high bbox diagonal
  NormalConvention convention = NormalConvention::opengl;
  int padding = -1;             // gutter dilation in texels; -1 = fill the whole background
  uint32_t seed = 1;            // AO / thickness ray sequence (results are deterministic)
  // Decoded images of high.textures (same indices), for the colour map; null or empty entries
  // fall back to vertex colours or the material colour.
  const std::vector<Image>* high_textures = nullptr;
};

// A baked map. Normals are stored encoded (n * 0.5 + 0.5); AO, curvature and thickness in [0, 1];
// height and position as raw float values (write them as EXR, or normalize with value_min/max).
struct BakedMap {
  BakeMap map;
  Image image;             // f32, linear; 1 channel (ao, height, curvature, thickness) or 3 (others)
  float value_min = 0.f;   // range of the raw values over covered texels (height, position, thickness)
  float value_max = 0.f;
};

struct BakeReport {
  std::vector<BakedMap> maps;
  std::vector<uint8_t> coverage;  // width*height, 1 where a texel lies under a low-poly chart
  uint64_t covered_texels = 0;
  uint64_t rays = 0;              // transfer rays cast (samples x directions)
  uint64_t missed_samples = 0;    // samples whose rays found no high-poly surface
  uint64_t total_samples = 0;
  float ray_distance = 0.f;       // the distance used
  std::vector<std::string> warnings;
  double seconds_setup = 0, seconds_transfer = 0, seconds_dilate = 0;  // BVH build, rays + maps, gutters
};

// Bakes `options.maps` of `high` onto `low`'s UVs. `low` must have UVs (throws Error otherwise);
// normals and MikkTSpace tangents are computed on `low` when it has none (so the caller can export
// them with the tangent-space map). Throws texforge::Error on empty meshes, a cage whose topology
// differs from `low`, or bad options.
BakeReport bake(const Mesh& high, Mesh& low, const BakeOptions& options, const ProgressCallback& progress = {});

// Converts a baked map to what a file holds: 8- or 16-bit (PNG) or float (EXR). Normal maps and
// [0,1] maps are quantized as they are; height/position/thickness are normalized to
// [value_min, value_max] for integer types. The DirectX convention is applied at bake time.
Image encode_baked_map(const BakedMap& map, PixelType type);

}  // namespace texforge
