// measure_distortion against analytic values: the cases of uvmetrics.py --self-test (with texel
// counts worked out by hand), per-chart normalization, mirrored charts, face_chart grouping,
// determinism across thread counts.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <random>

#include "core/mesh.hpp"
#include "test_util.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {
namespace {

// uvmetrics' self-test square: a 2x2 grid of quads (8 triangles) on a 3x3 square in z = 0, UV
// grid g in [0,1]^2 with step 0.5 (3D is 3x larger: normalization must remove the scale).
Mesh grid_square() {
  Mesh m;
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 3; ++x) {
      m.positions.push_back({1.5f * x, 1.5f * y, 0.f});
      m.uv.values.push_back({0.5f * x, 0.5f * y});
    }
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 2; ++x) {
      const uint32_t i = y * 3 + x;
      m.triangles.push_back({i, i + 1, i + 4});
      m.triangles.push_back({i, i + 4, i + 3});
    }
  m.uv.index = m.triangles;
  return m;
}

// The square cut along x = 0.5 into two UV charts: the right column (triangles 2, 3, 6, 7) uses
// duplicates 9, 10, 11 of uv 1, 4, 7, and the right chart is moved 0.1 to the right.
Mesh cut_square() {
  Mesh m = grid_square();
  for (uint32_t i : {1u, 4u, 7u}) m.uv.values.push_back(m.uv.values[i]);
  for (size_t f : {2u, 3u, 6u, 7u})
    for (uint32_t& i : m.uv.index[f]) i = i == 1 ? 9 : i == 4 ? 10 : i == 7 ? 11 : i;
  for (uint32_t i : {2u, 5u, 8u, 9u, 10u, 11u}) m.uv.values[i].x += 0.1f;
  for (Vec2f& u : m.uv.values) u = {u.x / 1.1f, u.y / 1.1f};
  return m;
}

TEST(UnwrapMetrics, IsometricSquareHasNoDistortion) {
  const DistortionReport r = measure_distortion(grid_square(), 256);
  EXPECT_EQ(r.mesh.faces, 8u);
  EXPECT_LT(r.mesh.angle_rms_deg, 1e-9);
  EXPECT_LT(r.mesh.angle_max_deg, 1e-9);
  EXPECT_NEAR(r.mesh.l2_stretch, 1.0, 1e-12);
  EXPECT_NEAR(r.mesh.linf_stretch, 1.0, 1e-12);
  EXPECT_LT(r.mesh.area_distortion, 1e-12);
  EXPECT_EQ(r.chart_count, 1u);
  EXPECT_EQ(r.mesh.flipped, 0u);
  EXPECT_EQ(r.mesh.mirrored_faces, 0u);
  EXPECT_EQ(r.mesh.degenerate_uv, 0u);
  EXPECT_EQ(r.overlap_texels, 0u);
  EXPECT_EQ(r.utilization, 1.0);  // every texel centre of [0,1]^2 covered exactly once
  EXPECT_EQ(r.seam_ratio, 0.0);
  EXPECT_TRUE(r.uv_in_unit_square);
  ASSERT_EQ(r.charts.size(), 1u);
  EXPECT_EQ(r.charts[0].stats.faces, 8u);
  EXPECT_EQ(r.charts[0].segment, -1);
}

TEST(UnwrapMetrics, AnisotropicMapHasKnownSanderStretch) {
  // u unchanged, v halved. After normalization (UV area 0.5 -> 9) the map UV -> 3D has singular
  // values 1/sqrt(2) and sqrt(2): L2 = sqrt((1/2 + 2) / 2) = sqrt(1.25), Linf = sqrt(2).
  Mesh m = grid_square();
  for (Vec2f& u : m.uv.values) u.y *= 0.5f;
  const DistortionReport r = measure_distortion(m, 256);
  EXPECT_NEAR(r.mesh.l2_stretch, std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(r.mesh.linf_stretch, std::sqrt(2.0), 1e-12);
  EXPECT_LT(r.mesh.area_distortion, 1e-12);  // uniform area scale: normalized away
  // Right angles stay right; the 45 degree corners become atan(1/2) and atan(2).
  const double d = 45.0 - std::atan(0.5) * 180 / M_PI;
  EXPECT_NEAR(r.mesh.angle_max_deg, d, 1e-9);
  EXPECT_NEAR(r.mesh.angle_rms_deg, std::sqrt(2 * d * d / 3), 1e-9);
  EXPECT_EQ(r.utilization, 0.5);
}

TEST(UnwrapMetrics, OneFlippedTriangleIsCountedAndOverlaps) {
  // The square mapped into [0.25, 0.75]^2; triangle 1 (0, 4, 3) uses uv 9, the mirror of uv 3
  // over the diagonal 0-4, so it lies on triangle 0 with the opposite orientation.
  Mesh m = grid_square();
  for (Vec2f& u : m.uv.values) u = {u.x * 0.5f + 0.25f, u.y * 0.5f + 0.25f};
  m.uv.values.push_back({0.5f, 0.25f});
  m.uv.index[1] = {0, 4, 9};
  const DistortionReport r = measure_distortion(m, 256);
  EXPECT_EQ(r.chart_count, 1u);  // still joined through the uv edge 0-4
  EXPECT_EQ(r.mesh.flipped, 1u);
  EXPECT_EQ(r.mesh.mirrored_faces, 0u);
  // Texel centres are the integers of uv * 256 - 0.5; triangle 0 is (63.5,63.5) (127.5,63.5)
  // (127.5,127.5) and owns its diagonal: sum_{x=64}^{127} (x - 63) = 2080 centres, all covered
  // twice. The 128x128 square loses triangle 1's old centres above the diagonal: 0+1+..+63 = 2016.
  EXPECT_EQ(r.overlap_texels, 2080u);
  EXPECT_DOUBLE_EQ(r.utilization, (16384.0 - 2016.0) / 65536.0);
  EXPECT_DOUBLE_EQ(r.overlap_fraction, 2080.0 / (16384.0 - 2016.0));
}

// Two separate triangles, each its own UV chart.
Mesh two_triangles(Vec2f a0, Vec2f a1, Vec2f a2, Vec2f b0, Vec2f b1, Vec2f b2) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 0, 0}, {6, 0, 0}, {5, 1, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  m.uv.values = {a0, a1, a2, b0, b1, b2};
  m.uv.index = m.triangles;
  return m;
}

TEST(UnwrapMetrics, OverlappingChartsCountTheirCommonTexels) {
  const Mesh m = two_triangles({0.1f, 0.1f}, {0.6f, 0.1f}, {0.1f, 0.6f}, {0.2f, 0.2f}, {0.7f, 0.2f}, {0.2f, 0.7f});
  const DistortionReport r = measure_distortion(m, 256);
  EXPECT_EQ(r.chart_count, 2u);
  // Common part x >= 0.2, y >= 0.2, x + y <= 0.7: centres i, j >= 51 with i + j <= 178 (no centre
  // lies on an edge): sum_{k=1}^{77} k = 3003. The triangles alone hold sum_{1}^{127} = 8128 and
  // sum_{1}^{128} = 8256 centres.
  EXPECT_EQ(r.overlap_texels, 3003u);
  EXPECT_DOUBLE_EQ(r.utilization, (8128.0 + 8256.0 - 3003.0) / 65536.0);
  EXPECT_EQ(r.mesh.flipped, 0u);
}

TEST(UnwrapMetrics, DisjointChartsDoNotOverlap) {
  const Mesh m = two_triangles({0.1f, 0.1f}, {0.6f, 0.1f}, {0.1f, 0.6f}, {0.65f, 0.2f}, {0.95f, 0.2f}, {0.65f, 0.7f});
  const DistortionReport r = measure_distortion(m, 256);
  EXPECT_EQ(r.chart_count, 2u);
  EXPECT_EQ(r.overlap_texels, 0u);
  EXPECT_GT(r.utilization, 0.1);
}

TEST(UnwrapMetrics, CutSquareSeamRatio) {
  // Unique 3D edges: 12 sides of 1.5 and 4 diagonals of 1.5*sqrt(2); the cut is 2 edges of 1.5.
  const DistortionReport r = measure_distortion(cut_square(), 256);
  EXPECT_EQ(r.chart_count, 2u);
  EXPECT_NEAR(r.seam_ratio, 3.0 / (18.0 + 6.0 * std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(r.mesh.l2_stretch, 1.0, 1e-6);  // both charts share one scale
  EXPECT_EQ(r.overlap_texels, 0u);
  ASSERT_EQ(r.charts.size(), 2u);
  EXPECT_EQ(r.charts[0].stats.faces, 4u);
  EXPECT_EQ(r.charts[1].stats.faces, 4u);
}

TEST(UnwrapMetrics, SeamsSurviveSplitVertices) {
  // An exporter that splits 3D vertices at the seam: bit-identical positions are welded first.
  Mesh m = cut_square();
  for (uint32_t v : {1u, 4u, 7u}) m.positions.push_back(m.positions[v]);
  for (size_t f : {2u, 3u, 6u, 7u})
    for (uint32_t& v : m.triangles[f]) v = v == 1 ? 9 : v == 4 ? 10 : v == 7 ? 11 : v;
  EXPECT_NEAR(measure_distortion(m, 64).seam_ratio, 3.0 / (18.0 + 6.0 * std::sqrt(2.0)), 1e-12);
}

TEST(UnwrapMetrics, StretchIsNormalizedPerChart) {
  // Right chart shrunk to half size: each chart alone is isometric, the mesh is not. Chart UV
  // areas u and u/4 for equal 3D areas; with s^2 = 9 / (1.25 u): squared singular values 0.625
  // (left) and 2.5 (right), so L2 = sqrt((0.625 + 2.5) / 2) = 1.25, Linf = sqrt(2.5), and
  // area distortion = (ln 1.6 + ln 2.5) / 2 = ln 2.
  Mesh m = cut_square();
  for (uint32_t i : {2u, 5u, 8u, 9u, 10u, 11u}) {
    Vec2f& u = m.uv.values[i];
    u = {0.6f / 1.1f + (u.x - 0.6f / 1.1f) * 0.5f, u.y * 0.5f};
  }
  const DistortionReport r = measure_distortion(m, 256);
  EXPECT_NEAR(r.mesh.l2_stretch, 1.25, 1e-6);
  EXPECT_NEAR(r.mesh.linf_stretch, std::sqrt(2.5), 1e-6);
  EXPECT_NEAR(r.mesh.area_distortion, std::log(2.0), 1e-6);
  ASSERT_EQ(r.charts.size(), 2u);
  for (const ChartReport& c : r.charts) {
    EXPECT_NEAR(c.stats.l2_stretch, 1.0, 1e-6);
    EXPECT_NEAR(c.stats.linf_stretch, 1.0, 1e-6);
    EXPECT_LT(c.stats.area_distortion, 1e-6);
    EXPECT_LT(c.stats.angle_max_deg, 1e-4);
  }
}

TEST(UnwrapMetrics, MirroredChartCountsAllItsFaces) {
  // Mirror the right chart (u -> 1 - u): all its 4 triangles turn clockwise. They are the
  // majority of their chart, so none is "flipped", but the chart is mirrored.
  Mesh m = cut_square();
  for (uint32_t i : {2u, 5u, 8u, 9u, 10u, 11u}) m.uv.values[i].x = 1.0f - m.uv.values[i].x + 0.5f;
  const DistortionReport r = measure_distortion(m, 128);
  EXPECT_EQ(r.chart_count, 2u);
  EXPECT_EQ(r.mesh.flipped, 0u);
  EXPECT_EQ(r.mesh.mirrored_faces, 4u);
  ASSERT_EQ(r.charts.size(), 2u);
  EXPECT_EQ(r.charts[0].stats.mirrored_faces, 0u);
  EXPECT_EQ(r.charts[1].stats.mirrored_faces, 4u);
  EXPECT_NEAR(r.mesh.l2_stretch, 1.0, 1e-6);  // a mirror is an isometry
  // The whole square mirrored: 8 mirrored faces in one chart.
  Mesh all = grid_square();
  for (Vec2f& u : all.uv.values) u.x = 1.0f - u.x;
  const DistortionReport ra = measure_distortion(all, 64);
  EXPECT_EQ(ra.mesh.mirrored_faces, 8u);
  EXPECT_EQ(ra.mesh.flipped, 0u);
  EXPECT_EQ(ra.overlap_texels, 0u);
  EXPECT_EQ(ra.utilization, 1.0);
}

TEST(UnwrapMetrics, FaceChartGroupsThePerChartReports) {
  Mesh m = grid_square();
  m.face_chart = {7, 7, 5, 5, 7, 7, 5, 5};  // left and right columns
  m.face_segment = {0, 0, 1, 1, 0, 0, 1, 0};
  m.segments = {{"a", -1}, {"b", -1}};
  const DistortionReport r = measure_distortion(m, 64);
  EXPECT_EQ(r.chart_count, 1u);  // the UV components are unchanged
  ASSERT_EQ(r.charts.size(), 2u);
  EXPECT_EQ(r.charts[0].id, 5u);
  EXPECT_EQ(r.charts[1].id, 7u);
  EXPECT_EQ(r.charts[0].stats.faces, 4u);
  EXPECT_EQ(r.charts[0].segment, 1);  // 3 of its 4 faces
  EXPECT_EQ(r.charts[1].segment, 0);
}

TEST(UnwrapMetrics, DegenerateUvTrianglesAreExcluded) {
  Mesh m = grid_square();
  m.uv.values.push_back(m.uv.values[0]);
  m.uv.index[1] = {0, 4, 9};  // uv 9 == uv 0: zero UV area
  const DistortionReport r = measure_distortion(m, 64);
  EXPECT_EQ(r.mesh.degenerate_uv, 1u);
  EXPECT_EQ(r.mesh.flipped, 0u);
  EXPECT_TRUE(std::isfinite(r.mesh.l2_stretch) && std::isfinite(r.mesh.angle_rms_deg));
  EXPECT_LT(r.mesh.angle_max_deg, 1e-9);  // the remaining triangles are isometric
}

TEST(UnwrapMetrics, NonFiniteAndHugeUvsGiveFiniteNumbers) {
  auto all_finite = [](const DistortionReport& r) {
    for (double v : {r.mesh.angle_rms_deg, r.mesh.angle_max_deg, r.mesh.l2_stretch, r.mesh.linf_stretch,
                     r.mesh.area_distortion, r.utilization, r.overlap_fraction, r.seam_ratio})
      if (!std::isfinite(v)) return false;
    return true;
  };
  Mesh m = grid_square();
  m.uv.values.push_back({std::nanf(""), 0.f});
  m.uv.index[1] = {0, 4, 9};  // NaN corner: treated as UV-degenerate
  const DistortionReport r = measure_distortion(m, 64);
  EXPECT_EQ(r.mesh.degenerate_uv, 1u);
  EXPECT_FALSE(r.uv_in_unit_square);
  EXPECT_TRUE(all_finite(r));
  EXPECT_LT(r.mesh.angle_max_deg, 1e-9);
  // A huge finite triangle (a wedge through the grid); next to its area (~1e60) the unit triangles
  // fall under the relative degeneracy threshold (1e-12 of the total UV area), as in uvmetrics.
  m.uv.values.push_back({1e30f, 1e30f});
  m.uv.index[2] = {1, 2, 10};
  const DistortionReport h = measure_distortion(m, 64);
  EXPECT_TRUE(all_finite(h));
  EXPECT_EQ(h.mesh.degenerate_uv, 7u);
  EXPECT_GT(h.utilization, 0.0);
}

TEST(UnwrapMetrics, MeshWithoutUvsThrows) {
  const Mesh m = test::cube();
  EXPECT_EQ(test::error_of([&] { measure_distortion(m); }), "mesh has no UVs");
}

TEST(UnwrapMetrics, SameReportWhateverTheThreadCount) {
  // A jittered 300x300 grid with random overlapping patches: exercises many raster bands.
  Mesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.3f, 0.3f), fold(-0.6f, 0.6f);
  const uint32_t n = 300;
  for (uint32_t y = 0; y <= n; ++y)
    for (uint32_t x = 0; x <= n; ++x) {
      m.positions.push_back({float(x) + jitter(rng), float(y) + jitter(rng), jitter(rng)});
      m.uv.values.push_back({(float(x) + fold(rng)) / n, (float(y) + fold(rng)) / n});
    }
  for (uint32_t y = 0; y < n; ++y)
    for (uint32_t x = 0; x < n; ++x) {
      const uint32_t i = y * (n + 1) + x;
      m.triangles.push_back({i, i + 1, i + n + 2});
      m.triangles.push_back({i, i + n + 2, i + n + 1});
    }
  m.uv.index = m.triangles;
  const DistortionReport a = measure_distortion(m, 1024);
  DistortionReport b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = measure_distortion(m, 1024);
  }
  EXPECT_GT(a.overlap_texels, 0u);  // the jitter folds some triangles over their neighbours
  EXPECT_GT(a.mesh.flipped, 0u);
  EXPECT_EQ(a.overlap_texels, b.overlap_texels);
  EXPECT_EQ(a.utilization, b.utilization);
  EXPECT_EQ(a.mesh.l2_stretch, b.mesh.l2_stretch);
  EXPECT_EQ(a.mesh.angle_rms_deg, b.mesh.angle_rms_deg);
  EXPECT_EQ(a.mesh.flipped, b.mesh.flipped);
  EXPECT_EQ(a.seam_ratio, b.seam_ratio);
}

}  // namespace
}  // namespace texforge
