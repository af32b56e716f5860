// Atlas packing by the charts' real shapes on a texel grid. Internal to unwrap/.
//
// Every chart is rasterized conservatively (a texel is taken when its square touches a triangle)
// at the common texel density, dilated by the padding, and placed at 4 rotations (its
// minimum-area rectangle's orientation and 90-degree steps; 45-degree steps up to 120 charts in
// the mask packer). One atlas at the largest density
// that fits (the default): bottom-left on real masks, the lowest row then leftmost column where
// the dilated mask misses every placed raw mask, so small charts fill the holes and notches of
// big ones. Several atlases, a fixed density or segment blocks: Tetris-style over a horizon (the
// lowest top, then the least wasted area below). Two charts' raw masks never share a texel, so
// their triangles cannot overlap.
#pragma once

#include <vector>

#include "core/math.hpp"
#include "core/mesh.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::unwrap_impl {

struct PackChart {
  std::vector<Vec2d>* uv;             // per local vertex, mesh units; rewritten to atlas [0,1]^2
  const std::vector<Tri>* triangles;  // local vertex ids
  uint32_t block = 0;                 // charts of one block (user segment) are packed together
};

struct PackResult {
  uint32_t atlases = 0;
  double texel_density = 0;              // texels per mesh unit
  std::vector<uint32_t> chart_atlas;     // per chart
  double fill = 0;                       // chart area at the texel density / atlas area (all atlases)
  double max_aspect = 1;                 // the longest chart's MinRect::aspect()
};

// Minimum-area bounding rectangle of a point set (via its convex hull): rotating the points by
// `angle` aligns it with the axes; `along` is its extent along its first edge, `across` the other.
struct MinRect {
  double angle = 0, along = 0, across = 0;
  double aspect() const;  // long side / short side (1 when degenerate)
};
MinRect min_area_rect(const std::vector<Vec2d>& pts);

// Pieces of a flattened chart (local UVs and triangles) whose minimum-area rectangle is longer
// than `max_aspect` : 1: cuts across the long axis into pieces of aspect about max_aspect / 2,
// each cut placed where it crosses the shortest inner edges near its even position; the label per
// local face (connected parts of every slab, numbered 0 .. *pieces - 1). All zero (one piece)
// when the chart is not that long.
std::vector<uint32_t> cut_long_chart(const std::vector<Vec2d>& uv, const std::vector<Tri>& tris, double max_aspect,
                                     uint32_t* pieces);

// Packs all charts. Throws texforge::Error when the charts do not fit in options.max_atlases
// atlases at options.texel_density (when that is set).
PackResult pack_charts(std::vector<PackChart>& charts, const PackOptions& options, bool by_block);

}  // namespace texforge::unwrap_impl
