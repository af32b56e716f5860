// texforge optimize: a GLB -> GLB transform for the web (issue 14).
//
// It works on the glTF document and its buffers, not on a texforge Mesh, so a GLB keeps whatever
// it holds (materials, samplers, nodes, animations, skins, extras): only triangle primitives'
// vertex/index data and images are rewritten, everything else is copied.
//   geometry: vertex cache + vertex fetch reordering (meshoptimizer), KHR_mesh_quantization
//             (positions as uint16 on a per-mesh grid with the dequantization on a child node,
//             normals/tangents int8 normalized, UVs uint16 normalized with KHR_texture_transform
//             when they leave [0,1], colours uint16 normalized), EXT_meshopt_compression
//   textures: decoded, halved while the texel density the mesh needs still holds (never
//             upscaled), re-encoded as WebP (EXT_texture_webp), JPEG or PNG at a quality; normal
//             maps at a higher WebP quality (or lossless, or PNG); an image that would grow unchanged in size is
//             kept as it was.
// WebP fallback rule: by default WebP only, with EXT_texture_webp in extensionsRequired (every
// current browser and three.js decode it); webp_fallback = true keeps a JPEG/PNG image as the
// texture's core source too (larger file, loads in viewers without WebP support).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/image.hpp"

namespace texforge::optimize {

enum class Preset { web, archive };
enum class TextureFormat { keep, webp, jpeg, png };

struct OptimizeOptions {
  bool reorder = true;      // vertex cache + fetch order
  bool quantize = true;     // KHR_mesh_quantization
  bool meshopt = true;      // EXT_meshopt_compression
  int position_bits = 14;   // 1..16, per mesh on its bounding box's longest side
  int normal_bits = 8;      // 1..8 (int8 storage)
  // KHR_draco_mesh_compression (--geometry draco) in place of quantization + meshopt, for each
  // triangle primitive that owns its vertex accessors (Draco compresses one primitive at a time);
  // primitives sharing vertex accessors, or with JOINTS/WEIGHTS/"_" attributes, fall back to
  // meshopt (and to KHR_mesh_quantization's normals/UVs, positions stay float). Draco quantizes:
  // positions at position_bits, the others at these bits.
  bool draco = false;
  int draco_normal_bits = 10, draco_texcoord_bits = 12, draco_color_bits = 10, draco_generic_bits = 12;
  // A level of detail (texforge optimize --lods N writes OUT.lod1.glb ... with 0.5^k): every
  // triangle list simplified to about this fraction of its triangles (meshopt_simplify), within
  // lod_error (a fraction of the mesh's extent). 1 = the full mesh.
  double lod_ratio = 1.0;
  float lod_error = 0.05f;
  int draco_speed = 3;  // Draco's encode/decode speed 0..10 (3 = draco_encoder's default level 7)
  TextureFormat texture_format = TextureFormat::webp;
  int texture_quality = 80;  // 1..100, colour and data textures (lossy)
  // Normal maps: lossy WebP at this quality (0 = lossless WebP); JPEG/PNG output keeps them PNG.
  int normal_quality = 90;
  bool webp_fallback = false;
  int max_texture_size = 2048;  // 0 = no limit; else the longest side at most this (halvings)
  // Texel density rule: the model's bounding-box diagonal shown across this many pixels; a texture
  // is halved while its mean density (sqrt(texels x UV area / surface area)) still gives at least
  // one texel per pixel. 0 = no density resizing.
  int screen_pixels = 2048;
};

OptimizeOptions preset_options(Preset preset);
// "web" / "archive"; throws texforge::Error naming the option otherwise.
Preset parse_preset(const std::string& name);
TextureFormat parse_texture_format(const std::string& name);
const char* texture_format_name(TextureFormat f);

struct PartSize {
  std::string part;  // "geometry", "image 0 (name)", "json", "other"
  std::string kind;  // geometry | image | json | other
  uint64_t bytes_before = 0, bytes_after = 0;
  std::string mime_before, mime_after;  // images
  int width_before = 0, height_before = 0, width_after = 0, height_after = 0;
  std::string role;  // images: color | color+alpha | normal | data | unused
};

struct OptimizeReport {
  uint64_t bytes_before = 0, bytes_after = 0;
  std::vector<PartSize> parts;
  std::vector<std::string> extensions_used;
  size_t primitives_optimized = 0, primitives_kept = 0;
  std::vector<std::string> warnings;
};

// A glTF document's bytes: GLB, or .gltf JSON (buffers and images by data URI or by file relative
// to `dir`; an empty dir refuses files). Returns the optimized GLB. Throws texforge::Error naming
// `name` on input it cannot read, or EXT_meshopt_compression / KHR_draco_mesh_compression input.
std::vector<uint8_t> optimize_gltf(std::span<const uint8_t> bytes, bool binary, const std::string& name,
                                   const std::string& dir, const OptimizeOptions& options,
                                   OptimizeReport* report = nullptr);

// --- pure pieces, exposed for tests ---

// How many times to halve a w x h texture: the most halvings for which sqrt(w h) / 2^k still holds
// `needed_side` texels (needed_side <= 0: no density limit), plus as many as the longest side needs
// to fit max_size (0 = none). Never negative (never upscales); stops at a 1-texel side.
int texture_halvings(int w, int h, double needed_side, int max_size);

// The texels per side a texture needs: screen_pixels / diagonal texels per unit length, times
// sqrt(surface area / UV area) (both summed over the triangles that use it).
double needed_texture_side(double surface_area, double uv_area, double diagonal, int screen_pixels);

// Box-filtered downsizing of an 8-bit image to w x h (linear light for sRGB colour when srgb).
Image downsize(const Image& image, int w, int h, bool srgb);

// Quantized position grid: q = round((p - origin) / step), step = longest side / (2^bits - 1).
struct PositionGrid {
  float origin[3];
  float step;
};
PositionGrid position_grid(const float lo[3], const float hi[3], int bits);

}  // namespace texforge::optimize
