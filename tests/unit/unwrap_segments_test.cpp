// unwrap --charts segments: one chart per disk-shaped segment, one cut for a cylinder segment
// (along a shortest path), splits with straightened borders, the distortion option, and the
// layout picture (RGBA, transparent background).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <set>

#include "test_util.hpp"
#include "topology/topology.hpp"
#include "unwrap/segment.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {
namespace {

void expect_valid(const Mesh& m) {
  ASSERT_EQ(m.uv.index.size(), m.triangles.size());
  const DistortionReport d = measure_distortion(m, 1024);
  EXPECT_EQ(d.mesh.flipped, 0u);
  EXPECT_EQ(d.mesh.mirrored_faces, 0u);
  EXPECT_EQ(d.overlap_texels, 0u);
  EXPECT_TRUE(d.uv_in_unit_square);
}

// Charts (UV-connected components, as uvmetrics counts them) per segment.
std::map<int32_t, std::set<int32_t>> charts_per_segment(const Mesh& m) {
  std::map<int32_t, std::set<int32_t>> out;
  for (size_t f = 0; f < m.triangles.size(); ++f) out[m.face_segment[f]].insert(m.face_chart[f]);
  return out;
}

// An open tube: `around` x `along` quads, radius 1, height h, axis z; both ends open.
Mesh tube(int around, int along, double h) {
  Mesh m;
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * std::numbers::pi * i / around;
      m.positions.push_back({float(std::cos(a)), float(std::sin(a)), float(h * j / along)});
    }
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      const uint32_t a = uint32_t(j * around + i), b = uint32_t(j * around + (i + 1) % around);
      const uint32_t c = a + uint32_t(around), d = b + uint32_t(around);
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  return m;
}

// 3D length of the chart borders (edges whose two faces do not share both UV indices, and mesh
// boundary edges).
double seam_length(const Mesh& m) {
  const Topology topo = build_topology(m);
  double len = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const uint32_t o = topo.opposite[3 * f + c];
      const uint32_t a = m.uv.index[f][c], b = m.uv.index[f][(c + 1) % 3];
      bool seam = o == kNone;
      if (!seam) {
        const uint32_t g = o / 3, d = o % 3;
        seam = m.uv.index[g][d] != b || m.uv.index[g][(d + 1) % 3] != a;
      }
      // an interior seam is met from both sides: count half each time
      if (seam) len += (o == kNone ? 1.0 : 0.5) * length(to_double(m.positions[m.triangles[f][c]]) -
                                                          to_double(m.positions[m.triangles[f][(c + 1) % 3]]));
    }
  return len;
}

UnwrapOptions segments_options(double limit = 4.0) {
  UnwrapOptions o;
  o.charts.source = ChartOptions::Source::segments;
  o.charts.segment_max_angle_rms_deg = limit;
  if (limit == 0) o.charts.segment_max_stretch = 0;  // no limit at all: one chart whenever valid
  return o;
}

TEST(UnwrapSegments, DiskSegmentsGiveOneChartEach) {
  // A sphere cut by the plane z = 0.3: a cap and the rest, both disks, doubly curved (the
  // automatic mode's 1.5-degree limit cuts them into several charts).
  Mesh m = test::icosphere(3);
  m.segments = {{"cap", -1}, {"body", -1}};
  m.face_segment.resize(m.triangles.size());
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const Tri& t = m.triangles[f];
    m.face_segment[f] = (m.positions[t[0]].z + m.positions[t[1]].z + m.positions[t[2]].z) / 3 > 0.3f ? 0 : 1;
  }
  Mesh automatic = m;
  const UnwrapReport ra = unwrap(automatic);
  const UnwrapReport r = unwrap(m, segments_options());
  expect_valid(m);
  const auto per = charts_per_segment(m);
  EXPECT_EQ(per.at(0).size(), 1u);
  EXPECT_EQ(r.charts, 2u) << "automatic mode gave " << ra.charts;
  EXPECT_EQ(r.cut_charts, 0u);
}

TEST(UnwrapSegments, CylinderSegmentGetsOneStraightCut) {
  Mesh m = tube(32, 12, 2.0);
  m.segments = {{"tube", -1}};
  m.face_segment.assign(m.triangles.size(), 0);
  const UnwrapReport r = unwrap(m, segments_options());
  expect_valid(m);
  EXPECT_EQ(r.charts, 1u);
  EXPECT_EQ(r.cut_charts, 1u);
  // Borders: the two rims (2 x 32 chords of the unit circle) plus the cut (counted once); the
  // shortest cut is a straight line of the tube's height 2 (a zigzag would be longer).
  const double rims = 2 * 32 * 2 * std::sin(std::numbers::pi / 32);
  EXPECT_NEAR(seam_length(m), rims + 2.0, 1e-3);
}

TEST(UnwrapSegments, ClosedSegmentSplitsInTwoWithAShortBorder) {
  // A whole sphere as one segment: closed, so it must be split; the straightened border stays
  // close to a great circle (2 pi) and is shorter than the Voronoi split's.
  Mesh m = test::icosphere(3);
  const Topology topo = build_topology(m);
  const unwrap_impl::FaceGeometry geo = unwrap_impl::face_geometry(m);
  std::vector<uint32_t> faces(m.triangles.size());
  for (uint32_t f = 0; f < faces.size(); ++f) faces[f] = f;
  auto border = [&](const std::array<std::vector<uint32_t>, 2>& h) {
    std::vector<uint8_t> label(faces.size(), 0);
    for (uint32_t f : h[1]) label[f] = 1;
    return unwrap_impl::split_border_length(m, topo, faces, label);
  };
  const auto voronoi = unwrap_impl::split_chart(topo, geo, faces);
  const auto smooth = unwrap_impl::smooth_split(m, topo, geo, faces);
  ASSERT_FALSE(smooth[0].empty());
  ASSERT_FALSE(smooth[1].empty());
  const double lv = border(voronoi), ls = border(smooth);
  std::printf("sphere split border: voronoi %.3f, straightened %.3f, great circle %.3f\n", lv, ls, 2 * std::numbers::pi);
  EXPECT_LE(ls, lv);
  EXPECT_LT(ls, 1.15 * 2 * std::numbers::pi) << "voronoi " << lv;  // measured 6.58 vs Voronoi 9.45
  // Each half is a disk.
  for (const auto& h : smooth) {
    const unwrap_impl::PartShape s = unwrap_impl::part_shape(m, topo, h);
    EXPECT_EQ(s.loops, 1u);
    EXPECT_EQ(s.euler, 1);
  }

  m.segments = {{"ball", -1}};
  m.face_segment.assign(m.triangles.size(), 0);
  const UnwrapReport r = unwrap(m, segments_options());
  expect_valid(m);
  EXPECT_EQ(r.charts, 2u);
}

TEST(UnwrapSegments, LimitTradesDistortionForCharts) {
  // 85% of a sphere as one disk segment: valid as one chart but strongly distorted.
  Mesh m = test::icosphere(3);
  m.segments = {{"bag", -1}, {"lid", -1}};
  m.face_segment.resize(m.triangles.size());
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const Tri& t = m.triangles[f];
    m.face_segment[f] = (m.positions[t[0]].z + m.positions[t[1]].z + m.positions[t[2]].z) / 3 > 0.7f ? 1 : 0;
  }
  Mesh strict = m, loose = m;
  const UnwrapReport rs = unwrap(strict, segments_options(1.0));
  const UnwrapReport rl = unwrap(loose, segments_options(0));
  expect_valid(strict);
  expect_valid(loose);
  EXPECT_EQ(charts_per_segment(loose).at(0).size(), 1u);
  EXPECT_GT(rs.charts, rl.charts);
}

TEST(UnwrapSegments, NoChartMixesSegmentsOnTheCube) {
  Mesh m = test::cube();
  m.segments = {{"a", -1}, {"b", -1}};
  m.face_segment.resize(m.triangles.size());
  for (size_t f = 0; f < m.triangles.size(); ++f) m.face_segment[f] = m.positions[m.triangles[f][0]].x > 0.5f;
  unwrap(m, segments_options());
  expect_valid(m);
  std::map<int32_t, int32_t> seg_of_chart;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    auto [it, fresh] = seg_of_chart.emplace(m.face_chart[f], m.face_segment[f]);
    EXPECT_EQ(it->second, m.face_segment[f]);
  }
}

TEST(UvLayout, TransparentWithWireframeByDefault) {
  Mesh m = tube(16, 4, 1.0);
  m.segments = {{"tube", -1}};
  m.face_segment.assign(m.triangles.size(), 0);
  unwrap(m, segments_options());
  const Image rgba = draw_uv_layout(m, 256);
  ASSERT_EQ(rgba.channels, 4);
  const Image rgb = draw_uv_layout(m, 256, LayoutOptions{false, false});
  ASSERT_EQ(rgb.channels, 3);
  // Outside the chart the picture is transparent; lines are opaque, the light fill partly
  // transparent.
  uint64_t opaque = 0, partial = 0, clear = 0;
  for (int y = 0; y < rgba.height; ++y)
    for (int x = 0; x < rgba.width; ++x) {
      const uint8_t a = rgba.row<uint8_t>(y)[4 * x + 3];
      (a == 255 ? opaque : a == 0 ? clear : partial) += 1;
    }
  EXPECT_GT(opaque, 200u);
  EXPECT_GT(partial, 2000u);
  EXPECT_GT(clear, 100u);
}

}  // namespace
}  // namespace texforge
