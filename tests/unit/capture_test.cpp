// Shape from silhouette on synthetic data with known answers: a sphere "photographed" by exact
// ray-sphere tests from rings of pinhole cameras. The hull must contain the sphere, its volume must
// match the analytic visual hull (every camera's tangent cone intersected, integrated by Monte
// Carlo), and the surface must be closed and two-manifold; segmentation, smoothing,
// simplification and the whole capture recipe are checked on the same scene.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <random>

#include "capture/capture.hpp"
#include "pipeline/pipeline.hpp"
#include "prepare/prepare.hpp"
#include "test_util.hpp"
#include "topology/topology.hpp"

namespace texforge {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 1.0;

double r2(int x, int y, int cx, int cy) { return double(x - cx) * (x - cx) + double(y - cy) * (y - cy); }
int64_t total_genus(const Mesh& m) {
  int64_t g = 0;
  for (const ComponentStats& c : component_stats(build_topology(m))) g += c.genus;
  return g;
}

// A camera at `eye` looking at the origin, y down in the image.
Camera look_at(Vec3d eye, int size) {
  Camera c;
  c.width = c.height = size;
  c.fx = c.fy = size * 1.2;
  c.cx = c.cy = size / 2.0;
  const Vec3d z = normalized(Vec3d{-eye.x, -eye.y, -eye.z});
  Vec3d up{0, 0, 1};
  if (std::fabs(z.z) > 0.95) up = {0, 1, 0};
  const Vec3d x = normalized(cross(z, up)), y = cross(z, x);
  c.R = {x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z};
  c.t = {-dot(x, eye), -dot(y, eye), -dot(z, eye)};
  return c;
}

// Rings at elevations -45, 0, +45 degrees plus the two poles, at distance 4.
std::vector<Camera> camera_rings(int size) {
  std::vector<Camera> cams;
  const double d = 4;
  for (int ring = -1; ring <= 1; ++ring) {
    const double el = ring * kPi / 4;
    const int n = ring == 0 ? 12 : 8;
    for (int i = 0; i < n; ++i) {
      const double az = 2 * kPi * (i + 0.5 * ring) / n;
      cams.push_back(look_at({d * std::cos(el) * std::cos(az), d * std::cos(el) * std::sin(az), d * std::sin(el)}, size));
    }
  }
  cams.push_back(look_at({0.01, 0, d}, size));
  cams.push_back(look_at({0.01, 0, -d}, size));
  return cams;
}

// Ray from the camera through a pixel centre: the distance along it to the sphere (or -1).
double hit_sphere(const Camera& cam, double px, double py) {
  const Vec3d o = camera_center(cam), dir = *pixel_ray(cam, {px, py});
  const double b = dot(o, dir), c = dot(o, o) - kRadius * kRadius, disc = b * b - c;
  return disc < 0 ? -1 : -b - std::sqrt(disc);
}

// Surface colour (sRGB in [0,1]) at p: bright enough everywhere to stand out from black.
Vec3d truth(Vec3d p) { return {0.6 + 0.3 * p.x, 0.6 + 0.25 * p.y, 0.6 + 0.2 * p.z}; }

// The photo (black background) and exact mask of the sphere.
PhotoView photograph(const Camera& cam) {
  PhotoView v;
  v.camera = cam;
  v.image = make_image(cam.width, cam.height, 3, PixelType::u8, ColorSpace::srgb);
  v.mask = make_image(cam.width, cam.height, 1, PixelType::u8, ColorSpace::linear);
  const Vec3d o = camera_center(cam);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const double t = hit_sphere(cam, x + 0.5, y + 0.5);
      if (t < 0) continue;
      const Vec3d c = truth(o + *pixel_ray(cam, {x + 0.5, y + 0.5}) * t);
      uint8_t* px = v.image.row<uint8_t>(y) + 3 * x;
      for (int k = 0; k < 3; ++k) px[k] = uint8_t(std::lround(255 * std::clamp(c[k], 0.0, 1.0)));
      v.mask.row<uint8_t>(y)[x] = 255;
    }
  return v;
}

// Analytic visual hull of the sphere: inside every camera's tangent cone.
bool in_analytic_hull(const std::vector<Camera>& cams, Vec3d p) {
  for (const Camera& c : cams) {
    const Vec3d o = camera_center(c), to_p = p - o, to_centre = Vec3d{0, 0, 0} - o;
    const double d = length(to_centre);
    const double cos_cone = std::sqrt(d * d - kRadius * kRadius) / d;
    if (dot(to_p, to_centre) < cos_cone * length(to_p) * d) return false;
  }
  return true;
}

double analytic_hull_volume(const std::vector<Camera>& cams) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  const int n = 200000;
  int in = 0;
  for (int i = 0; i < n; ++i) in += in_analytic_hull(cams, {u(rng), u(rng), u(rng)});
  return 2.6 * 2.6 * 2.6 * in / n;
}

struct Scene {
  std::vector<Camera> cams;
  std::vector<PhotoView> photos;
  std::vector<SilhouetteView> silhouettes;
};

const Scene& sphere_scene() {
  static const Scene s = [] {
    Scene sc;
    sc.cams = camera_rings(160);
    for (const Camera& c : sc.cams) {
      sc.photos.push_back(photograph(c));
      sc.silhouettes.push_back({c, sc.photos.back().mask});
    }
    return sc;
  }();
  return s;
}

TEST(Capture, SegmentationFindsTheObjectOnADarkBackground) {
  // Dark noisy background, a bright disk with a dark crack through it, a bright speck far away.
  Image img = make_image(200, 150, 3, PixelType::u8, ColorSpace::srgb);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> noise(0, 25);
  auto in_disk = [](int x, int y) { return (x - 90) * (x - 90) + (y - 70) * (y - 70) < 50 * 50; };
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      int v = noise(rng);
      if (in_disk(x, y)) v = (x == 90 || x == 91) ? 45 : 200 + noise(rng);
      if (x >= 180 && x < 183 && y >= 10 && y < 13) v = 230;
      for (int c = 0; c < 3; ++c) img.row<uint8_t>(y)[3 * x + c] = uint8_t(v);
    }
  SilhouetteReport r;
  const Image m = segment_silhouette(img, {}, &r);
  ASSERT_EQ(m.channels, 1);
  EXPECT_GT(r.otsu_threshold, 25);
  EXPECT_LT(r.otsu_threshold, 200);
  EXPECT_EQ(r.components_kept, 1u);
  EXPECT_FALSE(r.light_background);
  size_t both = 0, either = 0;
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      const bool a = m.row<uint8_t>(y)[x] >= 128, b = in_disk(x, y);
      both += a && b, either += a || b;
    }
  EXPECT_GT(double(both) / double(either), 0.98);  // the crack is closed, the speck gone
  EXPECT_EQ(m.row<uint8_t>(11)[181], 0);
}

TEST(Capture, SegmentationOfAPaleObjectWithDarkSpotsOnWhite) {
  // White background, a pale disk (close to white) with dark spots, one of them on its rim.
  Image img = make_image(200, 150, 3, PixelType::u8, ColorSpace::srgb);
  auto in_disk = [](int x, int y) { return (x - 100) * (x - 100) + (y - 75) * (y - 75) < 55 * 55; };
  auto in_spot = [](int x, int y) { return (x - 60) * (x - 60) + (y - 75) * (y - 75) < 15 * 15 || (x - 110) * (x - 110) + (y - 60) * (y - 60) < 12 * 12; };
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      uint8_t* p = img.row<uint8_t>(y) + 3 * x;
      const bool d = in_disk(x, y);
      p[0] = d ? (in_spot(x, y) ? 20 : 250) : 255;
      p[1] = d ? (in_spot(x, y) ? 20 : 232) : 255;
      p[2] = d ? (in_spot(x, y) ? 20 : 225) : 255;
    }
  SilhouetteReport r;
  const Image m = segment_silhouette(img, {}, &r);
  EXPECT_TRUE(r.light_background);
  size_t both = 0, either = 0;
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      const bool a = m.row<uint8_t>(y)[x] >= 128, b = in_disk(x, y);
      both += a && b, either += a || b;
    }
  EXPECT_GT(double(both) / double(either), 0.98);  // the whole disk, not its dark spots
}

TEST(Capture, SphereHullContainsTheSphereAndMatchesTheAnalyticHull) {
  const Scene& s = sphere_scene();
  HullOptions o;
  o.resolution = 96;
  HullReport r;
  const Mesh hull = visual_hull(s.silhouettes, o, &r);
  EXPECT_TRUE(is_closed_manifold(hull));
  const Topology topo = build_topology(hull);
  EXPECT_EQ(topo.component_count, 1u);
  const auto stats = component_stats(topo);
  EXPECT_EQ(stats[0].genus, 0);
  // The surface never cuts into the sphere (up to about a pixel, 4/192 world units at the sphere).
  double min_r = 1e9;
  for (const Vec3f& p : hull.positions) min_r = std::min(min_r, length(to_double(p)));
  EXPECT_GT(min_r, kRadius - 0.025);
  const double sphere = 4.0 / 3.0 * kPi;
  const double analytic = analytic_hull_volume(s.cams);
  EXPECT_GT(analytic, sphere);
  EXPECT_NEAR(r.volume, analytic, 0.03 * analytic) << "sphere " << sphere;
  EXPECT_NEAR(r.volume, enclosed_volume(hull), 1e-9);
  EXPECT_GT(r.exact_points, 0u);
  // The octree decides most of the grid without testing points one by one.
  EXPECT_LT(double(r.exact_points), 0.5 * (r.cells[0] + 1.0) * (r.cells[1] + 1.0) * (r.cells[2] + 1.0));
}

TEST(Capture, HullIsDeterministicOverThreadCountsAndRespectsTheVoxelSize) {
  const Scene& s = sphere_scene();
  HullOptions o;
  o.voxel = 0.05;
  HullReport r;
  const Mesh a = visual_hull(s.silhouettes, o, &r);
  EXPECT_DOUBLE_EQ(r.voxel, 0.05);
  EXPECT_NEAR(r.cells[0] * 0.05, 2.0, 0.5);  // the box fits the sphere (+ a margin of voxels)
  Mesh b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);  // same output on one thread
    b = visual_hull(s.silhouettes, o);
  }
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.positions, b.positions);
}

TEST(Capture, TaubinSmoothingKeepsTheVolumeAndSimplificationKeepsTheMeshClosed) {
  const Scene& s = sphere_scene();
  HullOptions o;
  o.resolution = 96;
  Mesh m = visual_hull(s.silhouettes, o);
  const double v0 = enclosed_volume(m);
  taubin_smooth(m);
  EXPECT_NEAR(enclosed_volume(m), v0, 0.01 * v0);
  EXPECT_TRUE(is_closed_manifold(m));
  SimplifyReport r;
  SimplifyOptions so;
  so.target_faces = 800;
  const Mesh low = simplify(m, so, &r);
  EXPECT_TRUE(r.simplified);
  EXPECT_LE(low.triangles.size(), 800u);
  EXPECT_GT(low.triangles.size(), 600u);
  EXPECT_TRUE(is_closed_manifold(low));
  EXPECT_NEAR(enclosed_volume(low), v0, 0.03 * v0);
}

TEST(Capture, CaptureAssetFromPhotosWithoutMasks) {
  const Scene& s = sphere_scene();
  std::vector<PhotoView> photos = s.photos;
  for (PhotoView& p : photos) p.mask = {};  // segmentation must find the sphere
  CaptureOptions o;
  o.hull.resolution = 64;
  o.simplify.target_faces = 1000;
  o.texture.resolution = 256;
  CaptureReport r;
  const Mesh m = capture_asset(photos, o, &r);
  EXPECT_LE(m.triangles.size(), 1000u);
  EXPECT_TRUE(r.closed_manifold);
  EXPECT_TRUE(is_closed_manifold(m));
  EXPECT_EQ(m.uv.index.size(), m.triangles.size());
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_FALSE(m.textures[0].data.empty());
  EXPECT_GT(r.coverage, 0.99);
  // Every camera ring sees the whole sphere; a handful of sliver faces of the simplified mesh can
  // still fail the photo module's shrunk-corner visibility test.
  EXPECT_LE(r.texture.faces_unseen, m.triangles.size() / 100);
  for (size_t i = 0; i < photos.size(); ++i) {
    EXPECT_TRUE(r.segmented[i]);
    // The segmented silhouette agrees with the exact mask.
    size_t both = 0, either = 0;
    for (size_t k = 0; k < s.photos[i].mask.data.size(); ++k) {
      const bool a = r.masks[i].data[k] >= 128, b = s.photos[i].mask.data[k] >= 128;
      both += a && b, either += a || b;
    }
    EXPECT_GT(double(both) / double(either), 0.98) << "view " << i;
  }
  EXPECT_NEAR(r.volume_final, analytic_hull_volume(s.cams), 0.06 * r.volume_final);
  ASSERT_FALSE(r.times.empty());
}

// Multi-view consistency (issue 13): a dim patch that only view 0 shows (a shadow or a fold the
// others do not see there) is removed from its silhouette; a bright one in view 1 (strongly
// object) is kept, counted and warned about; the hull is the same either way.
TEST(Capture, PixelsTheOtherViewsCarveAreBackgroundUnlessStronglyObject) {
  const Scene& s = sphere_scene();
  std::vector<PhotoView> photos = s.photos;
  for (PhotoView& p : photos) p.mask = {};
  auto patch = [&](size_t view, uint8_t value) {
    for (int y = 4; y < 28; ++y)
      for (int x = 4; x < 28; ++x) {
        uint8_t* px = photos[view].image.row<uint8_t>(y) + 3 * x;
        px[0] = px[1] = px[2] = value;
      }
  };
  patch(0, 70), patch(1, 250);  // 24 x 24 = 576 pixels each, far from the sphere's image
  CaptureOptions o;
  o.hull.resolution = 48;
  o.simplify.target_faces = 600;
  o.texture.resolution = 128;
  o.keep_silhouette_labels = true;
  CaptureReport r;
  capture_asset(photos, o, &r);
  // The patch is removed whole (plus a rim of the coarse grid's corners, as in every view).
  size_t patch_removed = 0;
  for (int y = 4; y < 28; ++y)
    for (int x = 4; x < 28; ++x) patch_removed += r.silhouette_labels[0].row<uint8_t>(y)[x] == kLabelInconsistent;
  EXPECT_GE(patch_removed, 560u);  // (the opening rounds its corners)
  EXPECT_GE(r.silhouettes[0].inconsistent_pixels, 576u);
  EXPECT_LT(r.silhouettes[0].inconsistent_pixels, 576u + 200u);
  EXPECT_EQ(r.masks[0].row<uint8_t>(15)[15], 0);
  EXPECT_EQ(r.silhouette_labels[0].row<uint8_t>(15)[15], kLabelInconsistent);
  EXPECT_NEAR(double(r.silhouettes[1].inconsistent_kept), 576, 40);
  EXPECT_EQ(r.masks[1].row<uint8_t>(15)[15], 255);
  for (size_t i = 2; i < photos.size(); ++i) EXPECT_LT(r.silhouettes[i].inconsistent_pixels, 200u) << "view " << i;
  bool warned = false;
  for (const std::string& w : r.warnings) warned |= w.rfind("view 1:", 0) == 0 || w.find("clearly object") != std::string::npos;
  EXPECT_TRUE(warned);
  // Off: the patch stays in view 0's silhouette; the hull does not change.
  CaptureOptions off = o;
  off.view_consistency = false;
  CaptureReport q;
  capture_asset(photos, off, &q);
  EXPECT_EQ(q.masks[0].row<uint8_t>(15)[15], 255);
  EXPECT_EQ(q.silhouettes[0].inconsistent_pixels, 0u);
  EXPECT_DOUBLE_EQ(q.volume_hull, r.volume_hull);
}

// A background-coloured spot inside one view's silhouette is kept as a through-hole by that view's
// segmentation; the other views' hull is solid there, so it is filled and the hull has no tunnel.
TEST(Capture, AHoleOnlyOneViewSeesIsFilledByTheOtherViews) {
  const Scene& s = sphere_scene();
  std::vector<PhotoView> photos = s.photos;
  for (PhotoView& p : photos) p.mask = {};
  for (int y = 0; y < 160; ++y)
    for (int x = 0; x < 160; ++x)
      if (r2(x, y, 80, 80) < 10 * 10) std::fill_n(photos[0].image.row<uint8_t>(y) + 3 * x, 3, uint8_t(0));
  CaptureOptions o;
  o.hull.resolution = 48;
  o.simplify.target_faces = 600;
  o.texture.resolution = 128;
  CaptureReport r;
  const Mesh m = capture_asset(photos, o, &r);
  EXPECT_EQ(r.silhouettes[0].holes_filled_by_views, 1u);
  EXPECT_GT(r.silhouettes[0].hole_pixels_filled_by_views, 250u);  // ~ pi 10^2 = 314
  EXPECT_EQ(r.silhouettes[0].holes_kept, 0u);
  EXPECT_EQ(r.masks[0].row<uint8_t>(80)[80], 255);
  EXPECT_EQ(total_genus(m), 0);
  CaptureOptions off = o;
  off.view_consistency = false;
  CaptureReport q;
  const Mesh t = capture_asset(photos, off, &q);
  EXPECT_EQ(q.silhouettes[0].holes_kept, 1u);
  EXPECT_EQ(q.masks[0].row<uint8_t>(80)[80], 0);
  EXPECT_EQ(total_genus(t), 1);  // the tunnel view 0 carved
}

TEST(Capture, BadInputIsAnError) {
  EXPECT_NE(test::error_of([] { visual_hull({}); }).find("no views"), std::string::npos);
  const Scene& s = sphere_scene();
  std::vector<SilhouetteView> v = {s.silhouettes[0], s.silhouettes[1]};
  v[1].mask = make_image(10, 10, 1, PixelType::u8, ColorSpace::linear);
  EXPECT_NE(test::error_of([&] { visual_hull(v); }).find("view 1: mask is 10x10 but its camera is 160x160"), std::string::npos);
  // Silhouettes that share no object: everything is carved.
  std::vector<SilhouetteView> empty = {s.silhouettes[0], s.silhouettes[5]};
  for (SilhouetteView& e : empty) std::fill(e.mask.data.begin(), e.mask.data.end(), uint8_t(0));
  EXPECT_NE(test::error_of([&] { visual_hull(empty); }).find("carved"), std::string::npos);
  EXPECT_NE(test::error_of([] { capture_asset({}); }).find("no photos"), std::string::npos);
}

}  // namespace
}  // namespace texforge
