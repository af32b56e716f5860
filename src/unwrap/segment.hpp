// Cutting a mesh into charts: automatic region growing, and splitting a chart in two. Charts are
// lists of face ids. Internal to unwrap/.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "core/mesh.hpp"
#include "topology/topology.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::unwrap_impl {

struct FaceGeometry {
  std::vector<Vec3d> normal;    // unit, or zero for a degenerate face
  std::vector<Vec3d> centroid;
  std::vector<double> area;
  std::vector<uint8_t> degenerate;  // repeated vertex index or area <= 1e-14 * total
};
FaceGeometry face_geometry(const Mesh& mesh);

// Which faces may share a chart: faces are joined only across manifold edges (topo.opposite) whose
// two faces have the same `group` (all zero = no restriction; segments and UV charts use it).
using FaceGroups = std::vector<uint32_t>;

// Region growing on normal deviation and compactness, then merging of tiny charts. Each returned
// chart is edge-connected; degenerate faces are left out (they get charts of their own later).
std::vector<std::vector<uint32_t>> grow_charts(const Mesh& mesh, const Topology& topo, const FaceGeometry& geo,
                                               const FaceGroups& groups, const ChartOptions& options);

// Faces in the same group and edge-connected (through manifold edges) form one chart each.
std::vector<std::vector<uint32_t>> connected_groups(const Topology& topo, const FaceGeometry& geo,
                                                    const FaceGroups& groups);

// Splits an edge-connected chart (>= 2 faces) in two edge-connected halves by growing from two
// faces far apart, by geodesic distance over face centroids.
std::array<std::vector<uint32_t>, 2> split_chart(const Topology& topo, const FaceGeometry& geo,
                                                 std::span<const uint32_t> faces);

// Shape of an edge-connected part (faces joined across manifold edges between part faces):
// boundary loops (boundary vertices grouped by boundary edges) and V - E + F over mesh vertices.
// A disk has 1 loop and euler 1; a genus-0 part with b loops has euler 2 - b.
struct PartShape {
  uint32_t loops = 0;
  int64_t euler = 0;
};
PartShape part_shape(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces);

// Cut edges (sorted mesh half-edge ids) that open a part with several boundary loops into one
// loop: b - 1 shortest edge paths (3D length, through interior vertices) each joining one more
// loop to those already joined. Empty when the part has fewer than 2 loops or no path exists.
std::vector<uint32_t> loop_cuts(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces);

// split_chart followed by border straightening: a face whose edges along the other half are
// longer than those along its own half changes sides, and pieces cut off from a half join the
// other one, until nothing changes; every step shortens the border, so the sawtooth of the
// Voronoi split goes. Both halves stay edge-connected and non-empty.
std::array<std::vector<uint32_t>, 2> smooth_split(const Mesh& mesh, const Topology& topo, const FaceGeometry& geo,
                                                  std::span<const uint32_t> faces);

// Border length between the two labels (0/1) of `faces` (local order) over part-internal edges.
double split_border_length(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces,
                           std::span<const uint8_t> label);

}  // namespace texforge::unwrap_impl
