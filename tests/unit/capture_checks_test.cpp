// Capture input checks and the unseen-area report on synthetic rings of pinhole cameras and
// hand-made masks (no carving, no rendering: fast).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "capture/checks.hpp"

namespace texforge {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kW = 64, kH = 48;

// A camera at `eye` looking at `target`, image up along +z where it can.
Camera look_at(Vec3d eye, Vec3d target) {
  Camera c;
  c.width = kW, c.height = kH;
  c.fx = c.fy = 60;
  c.cx = kW / 2.0, c.cy = kH / 2.0;
  const Vec3d z = normalized(target - eye);
  Vec3d up{0, 0, 1};
  if (std::fabs(z.z) > 0.95) up = {0, 1, 0};
  const Vec3d x = normalized(cross(z, up)), y = cross(z, x);
  c.R = {x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z};
  c.t = {-dot(x, eye), -dot(y, eye), -dot(z, eye)};
  return c;
}

Vec3d ring_eye(int i, int n) { return {4 * std::cos(2 * kPi * i / n), 4 * std::sin(2 * kPi * i / n), 1}; }

// A mask with a disk of radius r at (cx, cy).
Image disk_mask(double cx, double cy, double r) {
  Image m = make_image(kW, kH, 1, PixelType::u8, ColorSpace::linear);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if ((x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - cy) * (y + 0.5 - cy) <= r * r) m.row<uint8_t>(y)[x] = 255;
  return m;
}

std::vector<SilhouetteView> ring(int n) {
  std::vector<SilhouetteView> v;
  for (int i = 0; i < n; ++i) v.push_back({look_at(ring_eye(i, n), {0, 0, 0}), disk_mask(kW / 2.0, kH / 2.0, 12)});
  return v;
}

std::vector<std::string> names(size_t n) {
  std::vector<std::string> s;
  for (size_t i = 0; i < n; ++i) s.push_back("v" + std::to_string(i) + ".png");
  return s;
}

const CaptureFinding* find(const std::vector<CaptureFinding>& f, const std::string& code) {
  for (const CaptureFinding& x : f)
    if (x.code == code) return &x;
  return nullptr;
}

std::string codes(const std::vector<CaptureFinding>& f) {
  std::string s;
  for (const CaptureFinding& x : f) s += x.code + ": " + x.message + "\n";
  return s;
}

TEST(CaptureChecks, AGoodRingHasNoFindings) {
  const auto v = ring(8);
  const auto f = check_capture_views(v, names(8));
  EXPECT_TRUE(f.empty()) << codes(f);
  std::vector<Camera> cams;
  for (const auto& s : v) cams.push_back(s.camera);
  const CameraGeometry g = camera_geometry(cams);
  ASSERT_TRUE(g.converges);
  EXPECT_LT(length(g.point), 1e-9);
  EXPECT_GT(g.axis_spread_deg, 150);
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_LT(g.axis_distance[i], 1e-9);
    EXPECT_FALSE(g.behind[i] || g.outside[i]);
  }
}

TEST(CaptureChecks, OneOrTwoViewsAreAnErrorAFewAWarning) {
  for (int n : {1, 2}) {
    const auto f = check_capture_views(ring(n), names(size_t(n)));
    const CaptureFinding* e = find(f, "few_views");
    ASSERT_NE(e, nullptr) << n;
    EXPECT_EQ(e->level, FindingLevel::error);
    EXPECT_NE(e->message.find("at least 3"), std::string::npos) << e->message;
    EXPECT_EQ(f.front().level, FindingLevel::error);  // errors first
  }
  const auto f4 = check_capture_views(ring(4), names(4));
  ASSERT_NE(find(f4, "few_views"), nullptr);
  EXPECT_EQ(find(f4, "few_views")->level, FindingLevel::warning);
}

TEST(CaptureChecks, EmptyAndFullSilhouettesNameTheirViews) {
  auto v = ring(8);
  std::fill(v[2].mask.data.begin(), v[2].mask.data.end(), uint8_t(0));
  std::fill(v[6].mask.data.begin(), v[6].mask.data.end(), uint8_t(0));
  std::fill(v[5].mask.data.begin(), v[5].mask.data.end(), uint8_t(255));
  const auto f = check_capture_views(v, names(8));
  const CaptureFinding* e = find(f, "empty_silhouette");
  ASSERT_NE(e, nullptr) << codes(f);
  EXPECT_EQ(e->level, FindingLevel::error);
  EXPECT_EQ(e->views, (std::vector<size_t>{2, 6}));
  EXPECT_EQ(e->message.rfind("v2.png, v6.png: nothing segmented", 0), 0u) << e->message;
  const CaptureFinding* full = find(f, "full_silhouette");
  ASSERT_NE(full, nullptr);
  EXPECT_EQ(full->views, std::vector<size_t>{5});
  EXPECT_NE(full->message.find("v5.png"), std::string::npos);
  EXPECT_EQ(find(f, "fills_frame"), nullptr);  // a full mask is not also reported as filling the frame
}

TEST(CaptureChecks, AnObjectThatFillsTheFrameWarnsInAFewViewsAndFailsInMost) {
  // Object everywhere but a background window in the middle: 100% of the border, ~70% of the image.
  Image frame = make_image(kW, kH, 1, PixelType::u8, ColorSpace::linear);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) frame.row<uint8_t>(y)[x] = (x > 16 && x < 48 && y > 12 && y < 36) ? 0 : 255;
  auto v = ring(8);
  v[3].mask = frame;
  auto f = check_capture_views(v, names(8));
  const CaptureFinding* w = find(f, "fills_frame");
  ASSERT_NE(w, nullptr) << codes(f);
  EXPECT_EQ(w->level, FindingLevel::warning);
  EXPECT_EQ(w->views, std::vector<size_t>{3});
  EXPECT_NE(w->message.find("100% of the image border"), std::string::npos) << w->message;
  for (int i : {0, 1, 2, 4}) v[size_t(i)].mask = frame;
  f = check_capture_views(v, names(8));
  ASSERT_NE(find(f, "fills_frame"), nullptr);
  EXPECT_EQ(find(f, "fills_frame")->level, FindingLevel::error);
  EXPECT_EQ(find(f, "fills_frame")->views.size(), 5u);
}

TEST(CaptureChecks, AnObjectLeavingTheFrameIsAWarningNamingTheViews) {
  auto v = ring(8);
  v[1].mask = disk_mask(4, kH / 2.0, 10);        // cut by the left edge
  v[7].mask = disk_mask(kW / 2.0, kH - 3.0, 8);  // cut by the bottom edge
  v[4].mask = disk_mask(kW / 2.0, kH - 13.0, 12);  // ends a pixel above the bottom edge: inside
  const auto f = check_capture_views(v, names(8));
  const CaptureFinding* w = find(f, "leaves_frame");
  ASSERT_NE(w, nullptr) << codes(f);
  EXPECT_EQ(w->level, FindingLevel::warning);
  EXPECT_EQ(w->views, (std::vector<size_t>{1, 7}));
  EXPECT_EQ(views_leaving_frame(f), (std::vector<size_t>{1, 7}));
  EXPECT_EQ(f.size(), 1u) << codes(f);
}

TEST(CaptureChecks, ACameraTurnedAwayIsNamed) {
  auto v = ring(8);
  v[3].camera = look_at(ring_eye(3, 8), ring_eye(3, 8) * 2.0);  // looks outwards: the object is behind it
  // Camera 5 turned 60 degrees sideways (its half field of view is 28): the object is outside its image.
  const Vec3d e5 = ring_eye(5, 8), in = normalized(Vec3d{-e5.x, -e5.y, 0}), side = cross(in, Vec3d{0, 0, 1});
  v[5].camera = look_at(e5, e5 + in * 0.5 + side * std::sqrt(0.75));
  const auto f = check_capture_views(v, names(8));
  const CaptureFinding* b = find(f, "camera_behind");
  ASSERT_NE(b, nullptr) << codes(f);
  EXPECT_EQ(b->level, FindingLevel::error);
  EXPECT_EQ(b->views, std::vector<size_t>{3});
  EXPECT_NE(b->message.find("v3.png"), std::string::npos);
  EXPECT_NE(b->message.find("180 degrees off axis"), std::string::npos) << b->message;
  const CaptureFinding* o = find(f, "camera_off_target");
  ASSERT_NE(o, nullptr) << codes(f);
  EXPECT_EQ(o->level, FindingLevel::warning);
  EXPECT_EQ(o->views, std::vector<size_t>{5});
  // The common point is found from the other six cameras.
  std::vector<Camera> cams;
  for (const auto& s : v) cams.push_back(s.camera);
  const CameraGeometry g = camera_geometry(cams);
  EXPECT_LT(length(g.point), 1e-6);
  EXPECT_NEAR(g.off_axis_deg[5], 60, 2);
  EXPECT_TRUE(g.outside[5] && !g.behind[5]);
  EXPECT_TRUE(g.behind[3]);
}

TEST(CaptureChecks, ParallelCamerasAreAnError) {
  std::vector<SilhouetteView> v;
  for (int i = 0; i < 8; ++i) {
    const Vec3d eye{0.3 * i, -4, 1};
    v.push_back({look_at(eye, eye + Vec3d{0, 1, 0}), disk_mask(kW / 2.0, kH / 2.0, 12)});
  }
  auto f = check_capture_views(v, names(8));
  const CaptureFinding* p = find(f, "parallel_axes");
  ASSERT_NE(p, nullptr) << codes(f);
  EXPECT_EQ(p->level, FindingLevel::error);
  // Axes 20 degrees apart: a warning, not an error.
  v.clear();
  for (int i = 0; i < 8; ++i) {
    const double a = (i - 3.5) / 7 * 20 * kPi / 180;
    v.push_back({look_at({4 * std::sin(a), -4 * std::cos(a), 0}, {0, 0, 0}), disk_mask(kW / 2.0, kH / 2.0, 12)});
  }
  f = check_capture_views(v, names(8));
  EXPECT_EQ(find(f, "parallel_axes"), nullptr) << codes(f);
  ASSERT_NE(find(f, "narrow_axes"), nullptr) << codes(f);
  EXPECT_EQ(find(f, "narrow_axes")->level, FindingLevel::warning);
}

TEST(CaptureChecks, UnseenAreaIsPlacedByTheRingsUpAxis) {
  // A unit cube, two triangles per side, counter-clockwise from outside.
  Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.push_back({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
  const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) m.triangles.push_back({q[0], q[1], q[2]}), m.triangles.push_back({q[0], q[2], q[3]});
  // z = 0 (bottom, faces 0-1) and one triangle of z = 1 (top) unseen.
  std::vector<uint32_t> seen(12, 1);
  seen[0] = seen[1] = seen[2] = 0;
  std::vector<Camera> cams;
  for (const auto& s : ring(8)) cams.push_back(s.camera);
  const CoverageReport c = unseen_coverage(m, seen, cams);
  EXPECT_TRUE(c.has_up);
  EXPECT_NEAR(c.up.z, 1, 1e-9);
  EXPECT_EQ(c.faces, 12u);
  EXPECT_EQ(c.faces_unseen, 3u);
  EXPECT_NEAR(c.area, 6, 1e-9);
  EXPECT_NEAR(c.unseen_fraction(), 1.5 / 6, 1e-9);
  EXPECT_NEAR(c.bottom, 1.0 / 6, 1e-9);
  EXPECT_NEAR(c.top, 0.5 / 6, 1e-9);
  EXPECT_NEAR(c.side, 0, 1e-9);
  const std::string w = coverage_warning(c, 0.10);
  EXPECT_EQ(w.rfind("25% of the surface area no photo sees (3 of 12 faces; bottom 17%, top 8%, sides 0%)", 0), 0u) << w;
  EXPECT_NE(w.find("from below"), std::string::npos);
  EXPECT_TRUE(coverage_warning(c, 0.30).empty());

  // Photos turned by 90 degrees (image x is up): the cameras' image-up directions cancel out; the
  // up axis is then the normal of the ring's plane, away from where they look (down).
  for (Camera& cam : cams) {
    const auto R = cam.R;
    cam.R = {R[3], R[4], R[5], -R[0], -R[1], -R[2], R[6], R[7], R[8]};
    cam.t = {cam.t.y, -cam.t.x, cam.t.z};
  }
  const CoverageReport turned = unseen_coverage(m, seen, cams);
  ASSERT_TRUE(turned.has_up);
  EXPECT_NEAR(turned.up.z, 1, 1e-6);
  EXPECT_NEAR(turned.bottom, 1.0 / 6, 1e-9);
  // Cameras looking level at the object: up and down cannot be told apart.
  for (Camera& cam : cams) {
    const Vec3d e = camera_center(cam);
    cam = look_at({e.x, e.y, 0}, {0, 0, 0});
    const auto R = cam.R;
    cam.R = {R[3], R[4], R[5], -R[0], -R[1], -R[2], R[6], R[7], R[8]};
    cam.t = {cam.t.y, -cam.t.x, cam.t.z};
  }
  EXPECT_FALSE(unseen_coverage(m, seen, cams).has_up);
  EXPECT_EQ(coverage_warning(unseen_coverage(m, seen, cams), 0.1).rfind("25% of the surface area no photo sees (3 of 12 faces)", 0), 0u);
}

}  // namespace
}  // namespace texforge
