// Atlas packing by the charts' real shapes on a texel grid. Internal to unwrap/.
//
// Every chart is rasterized conservatively (a texel is taken when its square touches a triangle)
// at the common texel density, dilated by the padding, and dropped into the atlas Tetris-style:
// for every column offset (and rotation) the lowest position above the current horizon, choosing
// the placement with the lowest top and then the least wasted area below the chart. Two charts'
// raw masks never share a texel, so their triangles cannot overlap.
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
};

// Packs all charts. Throws texforge::Error when the charts do not fit in options.max_atlases
// atlases at options.texel_density (when that is set).
PackResult pack_charts(std::vector<PackChart>& charts, const PackOptions& options, bool by_block);

}  // namespace texforge::unwrap_impl
