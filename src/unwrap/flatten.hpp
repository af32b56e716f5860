// Flattening methods: one small function per method, each mapping a DiskChart to one UV per local
// vertex. Internal to unwrap/.
//
// Contract shared by all methods: the result has chart.vertex_count() finite entries, or is empty
// when the method failed (singular system, no convergence). A method does not promise an
// injective map (LSCM can flip triangles, a projection can fold); unwrap() checks every result
// and repairs or splits the chart. UVs are in mesh units (roughly isometric where the method
// allows it); packing scales them afterwards.
#pragma once

#include <vector>

#include "core/math.hpp"
#include "unwrap/chart.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::unwrap_impl {

using UV = std::vector<Vec2d>;

UV flatten(const DiskChart& chart, const FlattenOptions& options);

UV lscm(const DiskChart& chart);
UV abf(const DiskChart& chart, uint32_t iterations);
UV linear_abf(const DiskChart& chart);
UV dcp(const DiskChart& chart);
UV authalic(const DiskChart& chart);
// Fixed-boundary maps: boundary vertices on a circle by 3D arc length, interior by weights.
enum class BoundaryWeights { uniform, cotangent, floater, mean_value };
UV fixed_boundary(const DiskChart& chart, BoundaryWeights weights);
UV stretch_minimizing(const DiskChart& chart, uint32_t iterations);
UV arap(const DiskChart& chart, uint32_t iterations);
UV slim(const DiskChart& chart, uint32_t iterations, const UV* start = nullptr);
UV planar(const DiskChart& chart, Vec3d axis);
UV perspective(const DiskChart& chart, Vec3d eye);

// UVs from corner angles (3 per face, radians) by least squares, as in ABF++: every triangle's
// shape is fixed by its angles, two vertices are pinned. Used by abf and linear_abf.
UV uv_from_angles(const DiskChart& chart, const std::vector<double>& angles);

}  // namespace texforge::unwrap_impl
