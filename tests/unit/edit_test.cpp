// edit/: paint_segment on a planar square split in two segments with different UV scales:
// texels outside the segment bit-identical, checker cells of the surface's size and shape whatever
// the UV scale, the naive UV-space mode as a contrast, multiply keeping a shading gradient, the
// pattern map's Jacobian numbers, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/image.hpp"
#include "edit/edit.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

constexpr int kTex = 128;

// The unit square in the z = 0 plane (normal +z, world up +y in the plane), N x N cells; faces with
// x < 0.5 are segment "a", the rest "b". UVs: a isometric (0.92 texture widths per unit), b
// squeezed to half that vertically (0.92 across, 0.46 up), each segment its own UV chart.
Mesh two_segment_square(int N = 16) {
  Mesh m;
  auto vid = [&](int i, int j) { return uint32_t(j * (N + 1) + i); };
  for (int j = 0; j <= N; ++j)
    for (int i = 0; i <= N; ++i) m.positions.push_back({float(i) / N, float(j) / N, 0.f});
  m.segments = {{"a", 0}, {"b", 0}};
  const uint32_t offset_b = uint32_t((N + 1) * (N + 1));
  for (int seg = 0; seg < 2; ++seg)
    for (int j = 0; j <= N; ++j)
      for (int i = 0; i <= N; ++i) {
        const float x = float(i) / N, y = float(j) / N;
        if (seg == 0) m.uv.values.push_back({0.02f + x * 0.92f, 0.02f + y * 0.96f * 0.96f});
        else m.uv.values.push_back({0.52f + (x - 0.5f) * 0.92f, 0.02f + y * 0.46f});
      }
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const int seg = i < N / 2 ? 0 : 1;
      const uint32_t o = seg == 0 ? 0 : offset_b;
      const Tri t1{vid(i, j), vid(i + 1, j), vid(i + 1, j + 1)}, t2{vid(i, j), vid(i + 1, j + 1), vid(i, j + 1)};
      for (const Tri& t : {t1, t2}) {
        m.triangles.push_back(t);
        m.uv.index.push_back({t[0] + o, t[1] + o, t[2] + o});
        m.face_segment.push_back(seg);
      }
    }
  m.materials.push_back({});
  m.materials[0].base_color_texture = 0;
  return m;
}

// A base texture: a horizontal sRGB ramp (the "shading"), blue = 200 everywhere, background 0.
Image ramp_texture() {
  Image t = make_image(kTex, kTex, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < kTex; ++y)
    for (int x = 0; x < kTex; ++x) {
      uint8_t* p = t.row<uint8_t>(y) + 3 * x;
      p[0] = uint8_t(40 + x);
      p[1] = uint8_t(40 + x);
      p[2] = 200;
    }
  return t;
}

// Checker of 2 x 2 cells, `px` pixels each: black and white.
Image checker(int px) {
  Image t = make_image(2 * px, 2 * px, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < 2 * px; ++y)
    for (int x = 0; x < 2 * px; ++x)
      for (int c = 0; c < 3; ++c) t.row<uint8_t>(y)[3 * x + c] = ((x / px) ^ (y / px)) & 1 ? 255 : 0;
  return t;
}

// Mean distance (texels) between dark/light transitions of channel 0 along a row or column.
double mean_cell(const Image& t, bool along_x, int fixed, int from, int to) {
  std::vector<int> edges;
  auto dark = [&](int k) {
    const int x = along_x ? k : fixed, y = along_x ? fixed : k;
    return t.row<uint8_t>(y)[3 * x] < 128;
  };
  for (int k = from + 1; k < to; ++k)
    if (dark(k) != dark(k - 1)) edges.push_back(k);
  if (edges.size() < 2) return 0;
  return double(edges.back() - edges.front()) / double(edges.size() - 1);
}

uint64_t changed_in(const Image& a, const Image& b, int x0, int x1, int y0, int y1) {
  uint64_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      for (int c = 0; c < 3; ++c) n += a.row<uint8_t>(y)[3 * x + c] != b.row<uint8_t>(y)[3 * x + c];
  return n;
}

TEST(Edit, OutsideTheSegmentNothingChanges) {
  const Mesh m = two_segment_square();
  const Image base = ramp_texture();
  PaintOptions o;
  o.scale = 0.25;
  const PaintResult r = paint_segment(m, base, 1, checker(16), o);
  // Segment a's UVs end at u = 0.48 (texel 61.4), b's start at 0.52 (66.6): every texel up to
  // column 63 is a's or nearer to a's; above row 55 only background far from b.
  EXPECT_EQ(changed_in(base, r.texture, 0, 64, 0, kTex), 0u);
  EXPECT_EQ(changed_in(base, r.texture, 64, kTex, 0, 55), 0u);
  EXPECT_GT(r.report.changed_texels, 2000u);
  EXPECT_GT(r.report.gutter_texels, 0u);
  EXPECT_EQ(r.report.charts, 1u);
  EXPECT_TRUE(r.report.whole);
  EXPECT_NEAR(r.report.area, 0.5, 1e-9);
  EXPECT_LE(r.report.changed_texels, r.report.segment_texels + r.report.gutter_texels);
}

TEST(Edit, CheckerCellsHaveTheSurfaceSizeWhateverTheUvScale) {
  const Mesh m = two_segment_square();
  const Image base = ramp_texture();
  PaintOptions o;
  o.scale = 0.25;  // one tile = 0.25 mesh units: cells of 0.125
  // Segment a: UV scale 0.92 across and 0.9216 up: 0.125 units = 14.7 x 14.7 texels.
  const PaintResult a = paint_segment(m, base, 0, checker(16), o);
  EXPECT_NEAR(mean_cell(a.texture, true, 64, 6, 58), 0.125 * 0.92 * kTex, 1.0);
  EXPECT_NEAR(mean_cell(a.texture, false, 32, 8, 120), 0.125 * 0.9216 * kTex, 1.0);
  EXPECT_NEAR(a.report.pattern.aspect_mean, 1.0, 1e-3);
  EXPECT_LT(a.report.pattern.size_cv, 1e-3);
  EXPECT_LT(a.report.pattern.orientation_rms_deg, 0.1);
  // Segment b: squeezed UVs (0.92 across, 0.46 up), yet the same square cells on the surface:
  // 14.7 texels across, 7.4 up.
  const PaintResult b = paint_segment(m, base, 1, checker(16), o);
  EXPECT_NEAR(mean_cell(b.texture, true, 96, 70, 124), 0.125 * 0.92 * kTex, 1.0);
  EXPECT_NEAR(mean_cell(b.texture, false, 96, 66, 124), 0.125 * 0.46 * kTex, 1.0);
  EXPECT_NEAR(b.report.pattern.aspect_mean, 1.0, 1e-3);
  // Laid on the UVs instead (the naive way), b's cells are square in UV: twice as tall as wide on
  // the surface, and the Jacobian numbers say so.
  o.space = PaintSpace::uv;
  const PaintResult n = paint_segment(m, base, 1, checker(16), o);
  const double nx = mean_cell(n.texture, true, 96, 70, 124), ny = mean_cell(n.texture, false, 96, 66, 124);
  EXPECT_NEAR(nx / ny, 1.0, 0.15);
  EXPECT_NEAR(n.report.pattern.aspect_mean, 2.0, 0.01);
}

TEST(Edit, CurvedDiskIsFlattenedWholeAndKeepsSquareCells) {
  // The square bent around a vertical cylinder (radius 0.5: 115 degrees of arc): developable, so
  // the whole-segment flattening is an isometry; the arc length is the old x, so the same cells.
  Mesh m = two_segment_square();
  for (Vec3f& p : m.positions) {
    const float x = p.x;
    p.x = 0.5f * std::sin(x / 0.5f);
    p.z = 0.5f * std::cos(x / 0.5f);
  }
  const Image base = ramp_texture();
  PaintOptions o;
  o.scale = 0.25;
  const PaintResult b = paint_segment(m, base, 1, checker(16), o);
  EXPECT_TRUE(b.report.whole);
  EXPECT_LT(b.report.whole_aspect, 1.01);
  EXPECT_NEAR(mean_cell(b.texture, true, 96, 70, 124), 0.125 * 0.92 * kTex, 1.0);
  EXPECT_NEAR(mean_cell(b.texture, false, 96, 66, 124), 0.125 * 0.46 * kTex, 1.0);
  EXPECT_LT(b.report.pattern.aspect_mean, 1.01);
  EXPECT_LT(b.report.pattern.size_cv, 0.01);
  EXPECT_LT(b.report.pattern.orientation_rms_deg, 1.0);
  // Rotating the pattern by 90 degrees turns the cells' "up" away from the world's up.
  o.rotate_deg = 90;
  const PaintResult r = paint_segment(m, base, 1, checker(16), o);
  EXPECT_NEAR(r.report.pattern.orientation_rms_deg, 90.0, 1.0);
  EXPECT_EQ(changed_in(base, r.texture, 0, 64, 0, kTex), 0u);
}

TEST(Edit, ChartsOfOneSegmentContinueThePatternAcrossTheirSeam) {
  // Segment b cut in two UV charts at x = 0.75, the upper-x half turned 90 degrees in UV: chart
  // by chart, each is turned upright and moved so the pattern continues across the seam.
  Mesh m = two_segment_square();
  const uint32_t base_uv = uint32_t(m.uv.values.size());
  std::vector<uint32_t> copy(m.uv.values.size(), 0xffffffffu);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    if (m.face_segment[f] != 1) continue;
    const Tri& t = m.triangles[f];
    const float cx = (m.positions[t[0]].x + m.positions[t[1]].x + m.positions[t[2]].x) / 3;
    if (cx < 0.75f) continue;
    for (int c = 0; c < 3; ++c) {
      uint32_t& u = m.uv.index[f][c];
      if (copy[u] == 0xffffffffu) {
        const Vec3f p = m.positions[t[c]];
        // (x, y) in [0.75, 1] x [0, 1] -> turned 90 degrees, in the free top-right of the atlas.
        copy[u] = uint32_t(m.uv.values.size());
        m.uv.values.push_back({0.98f - p.y * 0.2f, 0.55f + (p.x - 0.75f) * 0.4f});
      }
      u = copy[u];
    }
  }
  ASSERT_GT(m.uv.values.size(), base_uv);
  const Image base = ramp_texture();
  PaintOptions o;
  o.scale = 0.25;
  // The segment is one planar disk: flattened whole by default; forced chart by chart here.
  EXPECT_TRUE(paint_segment(m, base, 1, checker(16), o).report.whole);
  o.whole_segment = false;
  const PaintResult s = paint_segment(m, base, 1, checker(16), o);
  EXPECT_FALSE(s.report.whole);
  EXPECT_EQ(s.report.charts, 2u);
  EXPECT_GT(s.report.pattern.seam_vertices, 10u);
  EXPECT_LT(s.report.pattern.seam_jump_tiles, 1e-4);
  EXPECT_LT(s.report.pattern.orientation_rms_deg, 0.1);
  o.space = PaintSpace::uv;
  const PaintResult n = paint_segment(m, base, 1, checker(16), o);
  EXPECT_GT(n.report.pattern.seam_jump_tiles, 0.3);
  EXPECT_GT(n.report.pattern.orientation_rms_deg, 30.0);
}

TEST(Edit, MultiplyKeepsTheShading) {
  const Mesh m = two_segment_square();
  const Image base = ramp_texture();
  Image grey = make_image(4, 4, 3, PixelType::f32, ColorSpace::linear);
  for (int y = 0; y < 4; ++y)
    for (int k = 0; k < 12; ++k) grey.row<float>(y)[k] = 0.5f;
  PaintOptions o;
  o.mode = PaintMode::multiply;
  const PaintResult mul = paint_segment(m, base, 0, grey, o);
  o.mode = PaintMode::replace;
  const PaintResult rep = paint_segment(m, base, 0, grey, o);
  o.mode = PaintMode::overlay;
  const PaintResult ovl = paint_segment(m, base, 0, grey, o);
  const int y = 64;
  for (int x = 8; x < 56; ++x) {
    const float b = srgb_to_linear(base.row<uint8_t>(y)[3 * x] / 255.f);
    const float got = srgb_to_linear(mul.texture.row<uint8_t>(y)[3 * x] / 255.f);
    EXPECT_NEAR(got, 0.5f * b, 0.004f) << x;
    // Replace paints the flat grey: the ramp is gone.
    EXPECT_NEAR(srgb_to_linear(rep.texture.row<uint8_t>(y)[3 * x] / 255.f), 0.5f, 0.004f) << x;
    // Overlay with a neutral 0.5 leaves the base as it is (within 8-bit rounding).
    EXPECT_NEAR(int(ovl.texture.row<uint8_t>(y)[3 * x]), int(base.row<uint8_t>(y)[3 * x]), 1) << x;
  }
  // The ramp survives multiply: the painted row still rises left to right.
  EXPECT_GT(mul.texture.row<uint8_t>(y)[3 * 55], mul.texture.row<uint8_t>(y)[3 * 8] + 10);
}

TEST(Edit, ContainKeepsThePatternAspectInsideTheBox) {
  const Mesh m = two_segment_square();
  const Image base = ramp_texture();
  // A 2:1 pattern contained in segment a (0.5 x 1 flat box): 0.5 wide, 0.25 tall, centred.
  Image wide = make_image(32, 16, 3, PixelType::u8, ColorSpace::srgb);
  for (auto& v : wide.data) v = 255;
  PaintOptions o;
  o.fit = PaintFit::contain;
  const PaintResult r = paint_segment(m, base, 0, wide, o);
  EXPECT_NEAR(r.report.tile_size.x, 0.5, 1e-6);
  EXPECT_NEAR(r.report.tile_size.y, 0.25, 1e-6);
  // Painted texels: about 0.5 x 0.25 of the surface at 0.92 x 0.9216 texture units per unit.
  const double expect = 0.5 * 0.25 * 0.92 * 0.9216 * kTex * kTex;
  EXPECT_NEAR(double(r.report.painted_texels), expect, 0.1 * expect);
}

TEST(Edit, Errors) {
  const Mesh m = two_segment_square();
  const Image base = ramp_texture();
  EXPECT_EQ(test::error_of([&] { paint_segment(m, base, 5, checker(4)); }), "segment 5 does not exist");
  EXPECT_EQ(test::error_of([&] { paint_segment(m, base, 0, Image{}); }), "pattern image is empty");
  Mesh no_uv = m;
  no_uv.uv = {};
  EXPECT_EQ(test::error_of([&] { paint_segment(no_uv, base, 0, checker(4)); }), "mesh has no UVs (unwrap it first)");
  Mesh no_seg = m;
  no_seg.segments.clear();
  no_seg.face_segment.clear();
  EXPECT_NE(test::error_of([&] { paint_segment(no_seg, base, 0, checker(4)); }).find("mesh has no segments"), std::string::npos);
  PaintOptions o;
  o.scale = -1;
  EXPECT_EQ(test::error_of([&] { paint_segment(m, base, 0, checker(4), o); }), "scale must be a finite number >= 0");
  Image grey = make_image(8, 8, 1, PixelType::u8, ColorSpace::srgb);
  EXPECT_EQ(test::error_of([&] { paint_segment(m, grey, 0, checker(4)); }),
            "base colour texture must be an 8- or 16-bit RGB or RGBA image");
}

}  // namespace
}  // namespace texforge
