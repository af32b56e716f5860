// Silhouettes that keep through-holes, fill dark creases, drop shadows (issue 13): synthetic
// photos of a few hundred pixels with known object masks.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "capture/capture.hpp"
#include "core/error.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

using Paint = std::function<void(int x, int y, uint8_t* rgb)>;

Image paint(int w, int h, const Paint& f) {
  Image img = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) f(x, y, img.row<uint8_t>(y) + 3 * x);
  return img;
}

double iou(const Image& m, const std::function<bool(int, int)>& truth) {
  size_t both = 0, either = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const bool a = m.row<uint8_t>(y)[x] >= 128, b = truth(x, y);
      both += a && b, either += a || b;
    }
  return either ? double(both) / double(either) : 1.0;
}

double r2(int x, int y, int cx, int cy) { return double(x - cx) * (x - cx) + double(y - cy) * (y - cy); }

// A ring (a handle seen face-on): a terracotta annulus on a light, slightly noisy background.
bool in_ring(int x, int y) { return r2(x, y, 80, 60) < 45 * 45 && r2(x, y, 80, 60) >= 22 * 22; }
Image ring_photo() {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> n(-4, 4);
  return paint(160, 120, [&](int x, int y, uint8_t* p) {
    const int e = n(rng);
    if (in_ring(x, y)) p[0] = uint8_t(190 + e), p[1] = uint8_t(100 + e), p[2] = uint8_t(70 + e);
    else p[0] = p[1] = p[2] = uint8_t(225 + e);
  });
}

TEST(Silhouette, AThroughHoleShowingTheBackgroundStaysAHole) {
  const Image img = ring_photo();
  SilhouetteReport r;
  const Image m = segment_silhouette(img, {}, &r);
  EXPECT_GT(iou(m, in_ring), 0.97);
  EXPECT_EQ(m.row<uint8_t>(60)[80], 0);  // the hole's centre
  EXPECT_EQ(r.holes_kept, 1u);
  EXPECT_GT(r.hole_pixels_kept, 1200u);  // ~ pi 22^2 = 1520 less the closing's bite
  // fill_holes all: the old behaviour, the hole becomes object.
  SilhouetteOptions all;
  all.fill_holes = HoleFill::all;
  const Image f = segment_silhouette(img, all, &r);
  EXPECT_EQ(f.row<uint8_t>(60)[80], 255);
  EXPECT_EQ(r.holes_kept, 0u);
  EXPECT_LT(iou(f, in_ring), 0.8);
}

// A bright disk on a dark noisy background with an enclosed dark region inside: a dim crease
// (Y 32, not the background's colour) is filled; a region of the background's own colour and
// noise is kept as a hole.
bool in_disk(int x, int y) { return r2(x, y, 80, 60) < 48 * 48; }
bool in_spot(int x, int y) { return r2(x, y, 80, 60) < 14 * 14; }
Image disk_with_spot(bool background_coloured) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> noise(0, 14);
  return paint(160, 120, [&](int x, int y, uint8_t* p) {
    int v = noise(rng);
    // The object shaded left to right (Y 90..230), as a lit object is.
    if (in_disk(x, y)) v = in_spot(x, y) ? (background_coloured ? noise(rng) : 32) : 90 + (x - 32) * 140 / 96;
    p[0] = p[1] = p[2] = uint8_t(v);
  });
}

TEST(Silhouette, ADarkCreaseInsideTheObjectIsFilledABackgroundColouredHoleIsNot) {
  SilhouetteReport r;
  const Image crease = segment_silhouette(disk_with_spot(false), {}, &r);
  EXPECT_FALSE(r.light_background);
  EXPECT_EQ(crease.row<uint8_t>(60)[80], 255);
  EXPECT_GT(iou(crease, in_disk), 0.98);
  EXPECT_EQ(r.holes_filled, 1u);
  EXPECT_EQ(r.holes_kept, 0u);
  const Image hole = segment_silhouette(disk_with_spot(true), {}, &r);
  EXPECT_EQ(hole.row<uint8_t>(60)[80], 0);
  EXPECT_EQ(r.holes_kept, 1u);
  EXPECT_GT(iou(hole, [](int x, int y) { return in_disk(x, y) && !in_spot(x, y); }), 0.95);
  // fill_holes none keeps even the crease open.
  SilhouetteOptions none;
  none.fill_holes = HoleFill::none;
  EXPECT_EQ(segment_silhouette(disk_with_spot(false), none).row<uint8_t>(60)[80], 0);
}

// A blue-grey object on a light warm-grey floor with a soft shadow beside it (the floor darkened
// to 55%, same chromaticity, smooth edges).
bool in_object(int x, int y) { return r2(x, y, 60, 55) < 30 * 30; }
double shadow_of(int x, int y) {
  const double d = std::sqrt(double(x - 100) * (x - 100) / 1.6 + double(y - 75) * (y - 75));
  return std::clamp((32 - d) / 10, 0.0, 1.0);
}
Image shadow_photo() {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 2);
  return paint(160, 120, [&](int x, int y, uint8_t* p) {
    if (in_object(x, y)) {
      p[0] = uint8_t(90 + n(rng)), p[1] = uint8_t(110 + n(rng)), p[2] = uint8_t(150 + n(rng));
      return;
    }
    const double k = 1 - 0.45 * shadow_of(x, y);
    const double b[3] = {215, 205, 190};
    for (int c = 0; c < 3; ++c) p[c] = uint8_t(std::clamp(b[c] * k + n(rng), 0.0, 255.0));
  });
}

TEST(Silhouette, ASoftShadowOnTheFloorIsRemoved) {
  const Image img = shadow_photo();
  SilhouetteOptions keep;
  keep.shadows = false;
  const Image with_shadow = segment_silhouette(img, keep);
  EXPECT_LT(iou(with_shadow, in_object), 0.85);  // without the rejection the shadow is object
  SilhouetteReport r;
  Image labels;
  const Image m = segment_silhouette(img, {}, &r, nullptr, &labels);
  EXPECT_GT(iou(m, in_object), 0.97);
  EXPECT_GT(r.shadow_pixels, 1000u);
  EXPECT_EQ(labels.row<uint8_t>(75)[110], kLabelShadow);
  EXPECT_EQ(labels.row<uint8_t>(55)[60], kLabelObject);
  EXPECT_EQ(labels.row<uint8_t>(5)[5], kLabelBackground);
  // The debug picture marks the shadow yellow.
  const Image dbg = silhouette_debug_image(img, labels);
  const uint8_t* s = dbg.row<uint8_t>(75) + 3 * 110;
  EXPECT_GT(s[0], 150);
  EXPECT_LT(s[2], 110);
}

TEST(Silhouette, GrabCutRefinementKeepsTheObjectAndReportsItsChanges) {
  const Image img = shadow_photo();
  SilhouetteOptions o;
  o.segmenter = Segmenter::grabcut;
  o.grabcut_size = 80;
  SilhouetteReport r;
  const Image m = segment_silhouette(img, o, &r);
  EXPECT_GT(iou(m, in_object), 0.96);
  const Image again = segment_silhouette(img, o);
  EXPECT_EQ(m.data, again.data);  // deterministic
  // The report counts what GrabCut changed against the basic mask.
  const Image basic = segment_silhouette(img);
  uint64_t added = 0, removed = 0;
  for (size_t i = 0; i < m.data.size(); ++i) added += m.data[i] && !basic.data[i], removed += !m.data[i] && basic.data[i];
  EXPECT_EQ(r.grabcut_added, added);
  EXPECT_EQ(r.grabcut_removed, removed);
}

TEST(Silhouette, ABackgroundPlateModelsAStripedBackdrop) {
  // Cloth with stripes of five colours (more than the border's k-means can hold) and an object.
  const uint8_t stripes[5][3] = {{40, 60, 90}, {200, 180, 60}, {90, 30, 30}, {30, 120, 50}, {160, 160, 160}};
  auto backdrop = [&](int x, int, uint8_t* p) {
    const uint8_t* c = stripes[(x / 9) % 5];
    p[0] = c[0], p[1] = c[1], p[2] = c[2];
  };
  auto object = [](int x, int y) { return r2(x, y, 80, 60) < 35 * 35; };
  const Image plate = paint(160, 120, backdrop);
  const Image img = paint(160, 120, [&](int x, int y, uint8_t* p) {
    if (object(x, y)) p[0] = 250, p[1] = 120, p[2] = 220;
    else backdrop(x, y, p);
  });
  SilhouetteReport r;
  const Image m = segment_silhouette(img, {}, &r, &plate);
  EXPECT_TRUE(r.plate);
  EXPECT_GT(iou(m, object), 0.98);
  const Image small = make_image(80, 60, 3, PixelType::u8, ColorSpace::srgb);
  EXPECT_THROW(segment_silhouette(img, {}, nullptr, &small), Error);
}

// A coloured object whose shaded half is as dark as the dark half of a two-tone grey backdrop
// (lit cloth and its fold): by luminance / colour distance the shaded half is background; its
// chromaticity (orange, the backdrop grey) makes it object.
bool in_pot(int x, int y) { return r2(x, y, 80, 60) < 36 * 36; }
Image shaded_pot_photo() {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> n(-2, 2);
  return paint(160, 120, [&](int x, int y, uint8_t* p) {
    const int e = n(rng);
    if (in_pot(x, y) && x >= 80) p[0] = uint8_t(200 + e), p[1] = uint8_t(120 + e), p[2] = uint8_t(80 + e);
    else if (in_pot(x, y)) p[0] = uint8_t(46 + e), p[1] = uint8_t(37 + e), p[2] = uint8_t(32 + e);  // Y ~ 39, orange-brown
    else p[0] = p[1] = p[2] = uint8_t((x < 80 ? 40 : 120) + e);
  });
}

TEST(Silhouette, AColouredObjectInShadeOnADarkFoldIsObjectByItsChromaticity) {
  const Image img = shaded_pot_photo();
  SilhouetteReport r;
  const Image m = segment_silhouette(img, {}, &r);
  EXPECT_TRUE(r.light_background);
  EXPECT_GT(iou(m, in_pot), 0.95);
  EXPECT_GT(r.chroma_threshold, 0);
  EXPECT_GT(r.chroma_pixels, 1500u);  // the shaded half: ~ pi 36^2 / 2 = 2036
  SilhouetteOptions off;
  off.chroma = false;
  SilhouetteReport q;
  const Image n = segment_silhouette(img, off, &q);
  EXPECT_LT(iou(n, in_pot), 0.8);
  EXPECT_EQ(q.chroma_pixels, 0u);
  // A grey shadow on the same backdrop is not coloured: the feature stays below its threshold.
  const Image grey = paint(160, 120, [&](int x, int y, uint8_t* p) { p[0] = p[1] = p[2] = uint8_t(in_pot(x, y) ? 70 : x < 80 ? 40 : 120); });
  SilhouetteReport g;
  segment_silhouette(grey, {}, &g);
  EXPECT_EQ(g.chroma_pixels, 0u);
}

// apply_view_consistency on plain images: silhouette pixels more than `margin` from the
// projection are removed unless strong; labels say so.
TEST(Silhouette, ViewConsistencyRemovesWhatTheProjectionLeavesEmptyUnlessStrong) {
  auto img = [](const std::function<bool(int, int)>& f) {
    Image m = make_image(60, 40, 1, PixelType::u8, ColorSpace::linear);
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 60; ++x) m.row<uint8_t>(y)[x] = f(x, y) ? 255 : 0;
    return m;
  };
  Image mask = img([](int x, int y) { return y >= 10 && y < 30 && x >= 5 && x < 55; });   // 50 x 20
  const Image proj = img([](int x, int y) { return y >= 10 && y < 30 && x >= 5 && x < 30; });  // the left 25 columns
  const Image strong = img([](int x, int) { return x >= 50; });                                // the right 5 columns
  Image labels = img([](int, int) { return false; });
  SilhouetteReport r;
  r.pixels = 60 * 40;
  r.foreground_fraction = 1000.0 / 2400;
  apply_view_consistency(mask, &labels, proj, strong, 2, r);
  // Columns 30, 31 are within the margin; 32..49 removed (18 x 20), 50..54 kept as strong (5 x 20).
  EXPECT_EQ(r.inconsistent_pixels, 360u);
  EXPECT_EQ(r.inconsistent_kept, 100u);
  EXPECT_EQ(mask.row<uint8_t>(20)[31], 255);
  EXPECT_EQ(mask.row<uint8_t>(20)[40], 0);
  EXPECT_EQ(labels.row<uint8_t>(20)[40], kLabelInconsistent);
  EXPECT_EQ(mask.row<uint8_t>(20)[52], 255);
  EXPECT_NEAR(r.foreground_fraction, 640.0 / 2400, 1e-12);
  EXPECT_NE(test::error_of([&] { apply_view_consistency(mask, nullptr, Image{}, strong, 2, r); }).find("mask's size"), std::string::npos);
}

}  // namespace
}  // namespace texforge
