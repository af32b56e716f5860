// edit: paint a pattern image into one segment of a mesh's base-colour texture (the editable
// texture map of ../shared/papers/editable-texture-map-ecommerce.txt).
//
//   PaintResult r = paint_segment(mesh, texture, segment, pattern, PaintOptions{});
//
// The pattern is laid on the segment's own flattened surface, not on its UVs: the whole segment
// is flattened once as one chart (ARAP, LSCM as a fallback) when it is a topological disk and that
// map is close to conformal (mean cell aspect <= max_aspect), else each of its UV charts is
// flattened alone (continuity across the charts' seams is then lost), all with the same scale (flat area = 3D area, so one
// flat unit is one mesh unit along the surface) and turned so that the world +Y axis (-Z where
// the surface faces up) projected on the surface points up in the pattern. Every texel sample of
// the segment (raster/texels.hpp: triangle + barycentrics) gets its flat point, hence a pattern
// point, sampled bilinearly in linear light. Only texels that the texel chart map gives to the
// segment change, plus the gutter texels whose nearest covered texel is one of them (redone from
// it); every other texel stays bit-identical.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.hpp"
#include "core/mesh.hpp"

namespace texforge {

enum class PaintMode {
  replace,   // the pattern's colour (its alpha blends it over the original)
  multiply,  // original x pattern, in linear light: the original's shading stays
  overlay,   // W3C overlay (base = original), in linear light: shading and tones stay
};
enum class PaintFit {
  contain,  // the whole pattern inside the segment's flat bounding box (aspect kept)
  cover,    // the pattern covers the whole box (aspect kept, cropped)
  tile,     // repeated, one tile `scale` mesh units wide along the surface
};
enum class PaintSpace {
  surface,  // on the segment's flattened surface (the default, what edit is for)
  uv,       // on the segment's UVs as they are (the naive baseline, for comparisons)
};

struct PaintOptions {
  PaintMode mode = PaintMode::replace;
  PaintFit fit = PaintFit::tile;
  PaintSpace space = PaintSpace::surface;
  // tile: width of one pattern tile in mesh units measured along the surface (0 = a quarter of the
  // flat box's shorter side); contain / cover: a factor on the fitted size (0 = 1).
  double scale = 0;
  double rotate_deg = 0;          // counter-clockwise on the surface seen from outside
  Vec2d offset_uv{0, 0};          // shift of the pattern in pattern widths / heights (right, up)
  int gutter = 8;                 // gutter texels redone around the segment's charts
  int grid = 3;                   // sub-texel samples per axis (1..8)
  // The whole-segment flattening is used when its area-weighted mean s1/s2 is at most this.
  double max_aspect = 1.1;
  bool whole_segment = true;  // false: always chart by chart
};

// How the pattern maps on the surface, over the segment's faces (area-weighted): per face the 2x2
// Jacobian from the surface (an orthonormal frame of the face) to pattern pixels, singular values
// s1 >= s2.
struct PatternMapStats {
  double aspect_mean = 1, aspect_p95 = 1, aspect_max = 1;  // s1 / s2 (1 = square cells)
  double size_cv = 0;           // coefficient of variation of sqrt(s1 s2) (cell size)
  double size_p95_over_p5 = 1;  // spread of the cell size
  double orientation_rms_deg = 0;  // pattern "up" vs the surface's projected world up, RMS
  // At the seams between the segment's UV charts: mesh vertices on them, and the mean distance
  // (in pattern tiles, before tiling wraps) between a vertex's pattern points in its charts: 0 =
  // the pattern continues across the seam (uv vertices sharing one UV count once).
  uint64_t seam_vertices = 0;
  double seam_jump_tiles = 0;
};

struct PaintReport {
  uint32_t segment = 0;
  std::string segment_name;
  uint32_t faces = 0;
  double area = 0;              // 3D area of the segment (mesh units^2)
  uint32_t charts = 0;          // UV charts of the segment
  bool whole = false;           // flattened as one chart (a disk) rather than chart by chart
  double whole_aspect = 0;      // mean s1/s2 of the whole-segment flattening (0: not a disk)
  Vec2d flat_size{0, 0};        // flat bounding box (mesh units)
  Vec2d tile_size{0, 0};        // one pattern tile / the fitted pattern (mesh units)
  uint64_t segment_texels = 0;  // texels owned by the segment
  uint64_t painted_texels = 0;  // of those, texels the pattern covers
  uint64_t gutter_texels = 0;   // gutter texels redone
  uint64_t changed_texels = 0;  // texels whose value differs from the input
  PatternMapStats pattern;
};

struct PaintResult {
  Image texture;
  PaintReport report;
};

std::string_view paint_mode_name(PaintMode m);
std::string_view paint_fit_name(PaintFit f);

// Throws texforge::Error when the mesh has no UVs or no segments, `segment` is out of range or has
// no faces, the texture is not 8/16-bit RGB(A), the pattern is empty, or an option is out of range.
PaintResult paint_segment(const Mesh& mesh, const Image& texture, uint32_t segment, const Image& pattern,
                          const PaintOptions& options = {});

// The segment's flat surface: per face of `faces` (the segment's faces, ascending), its corners'
// flat points in mesh units, oriented and placed as paint_segment lays the pattern.
struct SegmentFlattening {
  std::vector<uint32_t> faces;
  std::vector<std::array<Vec2d, 3>> flat;
  uint32_t charts = 0;
  bool whole = false;
  double whole_aspect = 0;  // mean s1/s2 of the whole-segment try (0: not a disk or no map)
};
SegmentFlattening flatten_segment(const Mesh& mesh, uint32_t segment, PaintSpace space = PaintSpace::surface,
                                  double max_aspect = 1.1, bool whole_segment = true);

}  // namespace texforge
