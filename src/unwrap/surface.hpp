// Flattening a given set of faces as one chart, for stages that need a surface parameterization
// of their own (texforge edit lays a pattern on a segment's flattened surface).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/mesh.hpp"
#include "topology/topology.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {

// Flattens `faces` (distinct indices into mesh.triangles, connected through manifold edges of
// `topo`) as one chart with `method` (LSCM as a fallback), in mesh units: the flat area equals
// the 3D area, counter-clockwise triangles stay counter-clockwise. The result has one entry per
// input face, in input order: the 2-D points of its three corners. Empty when the faces are not a
// topological disk or no method gives an injective map (the exact checks unwrap uses).
std::vector<std::array<Vec2d, 3>> flatten_faces(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces,
                                                FlattenMethod method = FlattenMethod::arap);

}  // namespace texforge
