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

}  // namespace texforge::unwrap_impl
