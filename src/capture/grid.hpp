// Internal to src/capture: the labelled grid the visual hull is carved on, and its surface. Shared
// by hull.cpp (visual_hull) and carve.cpp (refine_hull), plain data only.
//
//   HullGrid h = hull_grid(views, options, report, progress);   // steps 1-2 of visual_hull
//   ... relabel h.grid.label (carve.cpp: kInside -> kCarved) ...
//   Mesh m = grid_surface(h.grid, test, refine_steps);          // step 3: marching tetrahedra
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "capture/capture.hpp"

namespace texforge::capture_impl {

// Labels of the grid points. Only kInside is inside for the surface; kCarved marks points that
// were inside the visual hull and have been carved away since.
constexpr uint8_t kOutside = 0, kInside = 1, kCarved = 2;

struct LabelGrid {
  Vec3d origin{};
  double voxel = 1;
  int n[3] = {0, 0, 0};        // cells; points are (n+1) per axis
  std::vector<uint8_t> label;  // per point, index(i, j, k); the outer layer is kOutside
  size_t px() const { return size_t(n[0]) + 1; }
  size_t py() const { return size_t(n[1]) + 1; }
  size_t pz() const { return size_t(n[2]) + 1; }
  size_t index(size_t i, size_t j, size_t k) const { return i + px() * (j + py() * k); }
  Vec3d point(double i, double j, double k) const { return origin + Vec3d{i, j, k} * voxel; }
};

// Is a world point inside the solid? (the exact silhouette test, or that and more)
using PointTest = std::function<bool(const Vec3d&)>;

struct HullGrid {
  LabelGrid grid;
  PointTest inside;  // the exact silhouette point test (owns what it needs; outlives the views)
  int min_views = 1;
};

// Steps 1 and 2 of visual_hull (capture.hpp): the grid's box and spacing, its points labelled
// kInside / kOutside. Fills the report's grid fields (voxel, box, cells, octree cells, exact and
// inside points, seconds_carve). Throws as visual_hull does.
HullGrid hull_grid(const std::vector<SilhouetteView>& views, const HullOptions& options, HullReport& report,
                   const ProgressCallback& progress = {});

// Step 3: the closed two-manifold surface of the points labelled kInside (marching tetrahedra on
// the Kuhn split), each vertex bisected `refine_steps` times along its grid edge with `inside`
// (the edge's kInside end is taken as inside, the other as outside; no test: the midpoint).
Mesh grid_surface(const LabelGrid& grid, const PointTest& inside, int refine_steps);

}  // namespace texforge::capture_impl
