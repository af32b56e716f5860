// Photo-consistency refinement (refine_hull) on synthetic scenes with known answers: a textured
// cube with a square notch cut into its top, "photographed" by exact ray casting from rings of
// pinhole cameras (a procedural 3D colour, a little noise). No silhouette shows the notch, so the
// visual hull fills it; the refinement must carve it, leave a notch-free textured cube alone, and
// keep the mesh closed and two-manifold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "capture/capture.hpp"
#include "prepare/prepare.hpp"
#include "test_util.hpp"
#include "topology/topology.hpp"

namespace texforge {
namespace {

constexpr double kPi = 3.14159265358979323846;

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

// Rings at elevations -30, 0, 30, 60 degrees and the top pole, at distance 5.
std::vector<Camera> cameras(int size) {
  std::vector<Camera> cams;
  const double d = 5;
  const int count[4] = {6, 8, 8, 6};
  for (int ring = 0; ring < 4; ++ring) {
    const double el = (ring - 1) * kPi / 6;
    for (int i = 0; i < count[ring]; ++i) {
      const double az = 2 * kPi * (i + 0.3 * ring) / count[ring];
      cams.push_back(look_at({d * std::cos(el) * std::cos(az), d * std::cos(el) * std::sin(az), d * std::sin(el)}, size));
    }
  }
  cams.push_back(look_at({0.01, 0, d}, size));
  return cams;
}

// The solid: the cube [-1,1]^3 minus, when `notch`, the box [-0.45,0.45]^2 x [kFloor, inf).
constexpr double kFloor = 0.2, kHalfNotch = 0.45;

// The ray's parameter interval inside the box [lo, hi] (empty: t0 > t1).
void slab(Vec3d o, Vec3d d, Vec3d lo, Vec3d hi, double& t0, double& t1) {
  t0 = -1e30, t1 = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) t0 = 1e30, t1 = -1e30;
      continue;
    }
    double u = (lo[a] - o[a]) / d[a], v = (hi[a] - o[a]) / d[a];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u), t1 = std::min(t1, v);
  }
}

// Distance along the ray to the solid's surface, or -1.
double hit(Vec3d o, Vec3d d, bool notch) {
  double c0, c1;
  slab(o, d, {-1, -1, -1}, {1, 1, 1}, c0, c1);
  if (!(c0 <= c1) || c1 < 0) return -1;
  if (!notch) return c0;
  double n0, n1;
  slab(o, d, {-kHalfNotch, -kHalfNotch, kFloor}, {kHalfNotch, kHalfNotch, 10}, n0, n1);
  if (!(n0 <= n1) || !(n0 <= c0 && c0 < n1)) return c0;  // enters the cube outside the notch
  return n1 < c1 ? n1 : -1;                              // enters through the notch: its wall or floor
}

// Procedural colour (sRGB 0..1), textured at a scale of a few pixels everywhere.
Vec3d colour(Vec3d p) {
  auto w = [&](double a, double b, double c, double ph) { return std::sin(a * p.x + b * p.y + c * p.z + ph); };
  return {0.5 + 0.25 * w(5.5, 3, 4.5, 0) + 0.15 * w(-2.5, 7.5, 3.5, 1),
          0.5 + 0.25 * w(3.5, -6.5, 5, 2) + 0.15 * w(7, 1.5, -5.5, 3),
          0.5 + 0.25 * w(-4.5, 4, 7, 4) + 0.15 * w(2, -5, 7.5, 5)};
}

struct Scene {
  std::vector<Camera> cams;
  std::vector<Image> photos;
  std::vector<SilhouetteView> views;
  std::vector<const Image*> photo_ptrs() const {
    std::vector<const Image*> p;
    for (const Image& i : photos) p.push_back(&i);
    return p;
  }
};

Scene photograph(bool notch) {
  Scene s;
  s.cams = cameras(160);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> noise(-4, 4);
  for (const Camera& cam : s.cams) {
    Image img = make_image(cam.width, cam.height, 3, PixelType::u8, ColorSpace::srgb);
    Image mask = make_image(cam.width, cam.height, 1, PixelType::u8, ColorSpace::linear);
    const Vec3d o = camera_center(cam);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        uint8_t* px = img.row<uint8_t>(y) + 3 * x;
        const Vec3d d = *pixel_ray(cam, {x + 0.5, y + 0.5});
        const double t = hit(o, d, notch);
        if (t < 0) {
          for (int k = 0; k < 3; ++k) px[k] = uint8_t(std::clamp(10 + noise(rng), 0, 255));
          continue;
        }
        const Vec3d c = colour(o + d * t);
        for (int k = 0; k < 3; ++k) px[k] = uint8_t(std::clamp(int(std::lround(255 * c[k])) + noise(rng), 0, 255));
        mask.row<uint8_t>(y)[x] = 255;
      }
    s.photos.push_back(std::move(img));
    s.views.push_back({cam, std::move(mask)});
  }
  return s;
}

const Scene& notched() {
  static const Scene s = photograph(true);
  return s;
}

// Height of the mesh's highest surface above (x, y): a ray straight down.
double height_at(const Mesh& m, double x, double y) {
  double best = -1e9;
  for (const Tri& t : m.triangles) {
    const Vec3d a = to_double(m.positions[t[0]]), b = to_double(m.positions[t[1]]), c = to_double(m.positions[t[2]]);
    const double d = (b.y - c.y) * (a.x - c.x) + (c.x - b.x) * (a.y - c.y);
    if (std::fabs(d) < 1e-18) continue;
    const double l0 = ((b.y - c.y) * (x - c.x) + (c.x - b.x) * (y - c.y)) / d;
    const double l1 = ((c.y - a.y) * (x - c.x) + (a.x - c.x) * (y - c.y)) / d;
    const double l2 = 1 - l0 - l1;
    if (l0 < 0 || l1 < 0 || l2 < 0) continue;
    best = std::max(best, l0 * a.z + l1 * b.z + l2 * c.z);
  }
  return best;
}

double mean_notch_height(const Mesh& m) {
  double h = 0;
  int n = 0;
  for (double x : {-0.2, 0.0, 0.2})
    for (double y : {-0.2, 0.0, 0.2}) h += height_at(m, x + 0.013, y + 0.007), ++n;
  return h / n;
}

TEST(Carve, TheHullFillsTheNotchAndTheRefinementCarvesIt) {
  const Scene& s = notched();
  HullOptions ho;
  ho.resolution = 64;
  HullReport hr0;
  const Mesh hull = visual_hull(s.views, ho, &hr0);
  const double hull_height = mean_notch_height(hull);
  EXPECT_GT(hull_height, 0.95);  // no silhouette shows the notch: the hull's top is flat

  HullReport hr;
  CarveReport cr;
  const Mesh refined = refine_hull(s.views, s.photo_ptrs(), ho, CarveOptions{}, &hr, &cr);
  const double height = mean_notch_height(refined);
  // The notch is 0.8 deep (floor at 0.2): at least three quarters of it carved, never below it.
  EXPECT_LT(height, 1.0 - 0.75 * (1.0 - kFloor)) << "hull " << hull_height << ", " << cr.iterations << " iterations, carved " << cr.carved << ", kept "
                                                  << cr.kept_topology << ", unseen " << cr.unseen << " of " << cr.surface_voxels
                                                  << ", noise " << cr.noise << (cr.converged ? " converged" : "");
  EXPECT_GT(height, kFloor - 0.1);
  EXPECT_TRUE(is_closed_manifold(refined));
  const Topology topo = build_topology(refined);
  EXPECT_EQ(topo.component_count, 1u);
  EXPECT_EQ(component_stats(topo)[0].genus, 0);
  // Volume: the true solid is 8 - 0.9^2 x 0.8 = 7.352; the refined one's error is under 0.6 x the
  // hull's (measured 0.49 x) and it is not eroded below the truth by more than a few percent.
  const double truth = 8 - 4 * kHalfNotch * kHalfNotch * (1 - kFloor);
  EXPECT_LT(std::fabs(hr.volume - truth), 0.6 * std::fabs(hr0.volume - truth)) << hr.volume << " hull " << hr0.volume;
  EXPECT_GT(hr.volume, 0.97 * truth);
  std::printf("notch: hull height %.3f volume %.4f; refined height %.3f volume %.4f (truth 0.2, %.4f); carved %lu in %d iterations, %.2f s\n", hull_height, hr0.volume, height, hr.volume, truth, (unsigned long)cr.carved, cr.iterations, cr.seconds);
  EXPECT_GT(cr.carved, 0u);
  EXPECT_EQ(cr.inside_after, cr.inside_before - cr.carved);
  EXPECT_GE(cr.iterations, 2);
  EXPECT_NEAR(hr.volume, enclosed_volume(refined), 1e-9);
  EXPECT_GT(cr.noise, 0.5);
  EXPECT_LT(cr.noise, 8);
}

TEST(Carve, ATexturedCubeWithoutANotchIsLeftAlone) {
  const Scene s = photograph(false);
  HullOptions ho;
  ho.resolution = 64;
  HullReport hr0, hr;
  const Mesh hull = visual_hull(s.views, ho, &hr0);
  CarveReport cr;
  const Mesh refined = refine_hull(s.views, s.photo_ptrs(), ho, CarveOptions{}, &hr, &cr);
  EXPECT_TRUE(is_closed_manifold(refined));
  EXPECT_LE(hr.volume, hr0.volume + 1e-9);
  EXPECT_GT(hr.volume, 0.97 * 8.0) << "hull " << hr0.volume;  // the cube itself is not eroded
  EXPECT_GT(mean_notch_height(refined), 0.95);
  std::printf("cube: hull volume %.4f refined %.4f carved %lu in %d iterations, %.2f s\n", hr0.volume, hr.volume, (unsigned long)cr.carved, cr.iterations, cr.seconds);
}

TEST(Carve, NoIterationsIsTheVisualHull) {
  const Scene& s = notched();
  HullOptions ho;
  ho.resolution = 48;
  const Mesh hull = visual_hull(s.views, ho);
  CarveReport cr;
  const Mesh same = refine_hull(s.views, s.photo_ptrs(), ho, carve_preset("none"), nullptr, &cr);
  EXPECT_EQ(hull.triangles, same.triangles);
  EXPECT_EQ(hull.positions, same.positions);
  EXPECT_EQ(cr.carved, 0u);
}

TEST(Carve, BadInputIsAnError) {
  const Scene& s = notched();
  std::vector<const Image*> few = {s.photo_ptrs()[0]};
  EXPECT_NE(test::error_of([&] { refine_hull(s.views, few); }).find("1 photos for 29 views"), std::string::npos);
  Image grey = make_image(160, 160, 1, PixelType::u8, ColorSpace::srgb);
  std::vector<const Image*> p = s.photo_ptrs();
  p[3] = &grey;
  EXPECT_NE(test::error_of([&] { refine_hull(s.views, p); }).find("view 3: the photo must be 8-bit RGB"), std::string::npos);
  EXPECT_NE(test::error_of([] { carve_preset("best"); }).find("--carve: 'best'"), std::string::npos);
}

}  // namespace
}  // namespace texforge
