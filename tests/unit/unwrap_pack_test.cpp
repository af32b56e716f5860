// Packing: the bottom-left mask packer fills the atlas, and long charts (a turbine blade: two
// 10:1 charts) are cut across and packed again so that the atlas is at least half full.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "unwrap/unwrap.hpp"

namespace texforge {
namespace {

// A twisted, cambered, tapered blade, span 10 x chord 1, open at both ends (bench/blade.py).
Mesh blade(int span_steps = 60, int chord_steps = 10) {
  struct P {
    double u;
    int side;
  };
  std::vector<P> ring;
  for (int i = 0; i <= chord_steps; ++i) ring.push_back({double(i) / chord_steps, 1});
  for (int i = chord_steps - 1; i > 0; --i) ring.push_back({double(i) / chord_steps, -1});
  Mesh m;
  for (int j = 0; j <= span_steps; ++j) {
    const double z = 10.0 * j / span_steps, a = 40.0 * std::numbers::pi / 180 * j / span_steps;
    const double chord = 1.0 - 0.3 * j / span_steps;
    for (const P& p : ring) {
      const double camber = 0.32 * p.u * (1 - p.u), thick = 0.24 * p.u * (1 - p.u);
      const double x = (p.u - 0.5) * chord, y = (camber + p.side * thick / 2) * chord;
      m.positions.push_back({float(x * std::cos(a) - y * std::sin(a)), float(x * std::sin(a) + y * std::cos(a)), float(z)});
    }
  }
  const uint32_t n = uint32_t(ring.size());
  for (uint32_t j = 0; j < uint32_t(span_steps); ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t a = j * n + i, b = j * n + (i + 1) % n, c = a + n, d = b + n;
      m.triangles.push_back({a, d, b});
      m.triangles.push_back({a, c, d});
    }
  return m;
}

void expect_valid(const Mesh& m, const DistortionReport& d) {
  EXPECT_EQ(d.mesh.flipped, 0u);
  EXPECT_EQ(d.mesh.mirrored_faces, 0u);
  EXPECT_EQ(d.overlap_texels, 0u);
  EXPECT_TRUE(d.uv_in_unit_square);
  for (const Vec2f& p : m.uv.values) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y));
}

TEST(UnwrapPack, LongBladeIsCutAndFillsHalfTheAtlas) {
  Mesh m = blade();
  UnwrapOptions o;
  o.pack.resolution = 512;
  const UnwrapReport r = unwrap(m, o);
  const DistortionReport d = measure_distortion(m, 1024);
  expect_valid(m, d);
  EXPECT_GE(d.utilization, 0.5);
  EXPECT_GT(r.aspect_cuts, 0u);
  EXPECT_LE(r.max_chart_aspect, o.charts.max_chart_aspect);
  EXPECT_LE(d.mesh.angle_rms_deg, 1.5);  // pieces keep their chart's flattening

  // Without cuts the two long charts leave most of the square empty (what the cut fixes).
  Mesh plain = blade();
  o.charts.max_chart_aspect = 0;
  const UnwrapReport r0 = unwrap(plain, o);
  const DistortionReport d0 = measure_distortion(plain, 1024);
  expect_valid(plain, d0);
  EXPECT_EQ(r0.aspect_cuts, 0u);
  EXPECT_GT(r0.max_chart_aspect, 6.0);
  EXPECT_LT(d0.utilization, 0.4);
  EXPECT_LT(r0.charts, r.charts);

  // Segments mode never cuts (a segment stays in as few charts as possible).
  Mesh seg = blade();
  seg.face_segment.assign(seg.triangles.size(), 0);
  UnwrapOptions so;
  so.pack.resolution = 512;
  so.charts.source = ChartOptions::Source::segments;
  const UnwrapReport rs = unwrap(seg, so);
  expect_valid(seg, measure_distortion(seg, 1024));
  EXPECT_EQ(rs.aspect_cuts, 0u);
}

// Many charts of different sizes (separate squares and strips): the mask packer keeps them apart
// by the padding and fills the atlas well.
TEST(UnwrapPack, ManyChartsFillTheAtlasWithoutOverlap) {
  Mesh m;
  for (int i = 0; i < 150; ++i) {
    const float w = 0.2f + 0.05f * float(i % 7), h = 0.2f + 0.03f * float(i % 11);
    const float x = 3.0f * float(i % 15), y = 3.0f * float(i / 15);
    const uint32_t b = uint32_t(m.positions.size());
    m.positions.push_back({x, y, 0});
    m.positions.push_back({x + w, y, 0});
    m.positions.push_back({x + w, y + h, 0});
    m.positions.push_back({x, y + h, 0});
    m.triangles.push_back({b, b + 1, b + 2});
    m.triangles.push_back({b, b + 2, b + 3});
  }
  UnwrapOptions o;
  o.pack.resolution = 512;
  const UnwrapReport r = unwrap(m, o);
  EXPECT_EQ(r.charts, 150u);
  const DistortionReport d = measure_distortion(m, 512);
  expect_valid(m, d);
  EXPECT_GE(d.utilization, 0.6);
  EXPECT_GE(r.fill, 0.6);
}

}  // namespace
}  // namespace texforge
