// render/: fill rule, depth order, perspective-correct interpolation, clipping, texturing,
// supersampled resolve, orbit conventions and determinism, each against an analytic answer.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/camera.hpp"
#include "io/cameras.hpp"
#include "io/io.hpp"
#include "render/render.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

// A camera on +z at distance d looking at the origin (world y up -> image up).
Camera front_camera(int w, int h, double f, double cx, double cy, double d) {
  Camera c;
  c.width = w, c.height = h;
  c.fx = c.fy = f, c.cx = cx, c.cy = cy;
  c.R = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  c.t = {0, 0, d};
  return c;
}

// The square [-1,1]^2 at z = z0 as n x n quads (2 triangles each, alternating diagonals), with
// uvs ((x+1)/2, (y+1)/2). Interior vertices jittered by up to `jitter` cells; every `flip`-th
// triangle wound clockwise (0 = none).
Mesh grid_square(int n, float jitter = 0, int flip = 0, float z0 = 0, unsigned seed = 1) {
  Mesh m;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-jitter, jitter);
  const float cell = 2.f / float(n);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      Vec3f p{-1.f + cell * float(i), -1.f + cell * float(j), z0};
      if (i > 0 && i < n && j > 0 && j < n && jitter > 0) p.x += u(rng) * cell, p.y += u(rng) * cell;
      m.positions.push_back(p);
    }
  auto id = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) {
        m.triangles.push_back({a, b, c});
        m.triangles.push_back({a, c, d});
      } else {
        m.triangles.push_back({a, b, d});
        m.triangles.push_back({b, c, d});
      }
    }
  if (flip > 0)
    for (size_t f = 0; f < m.triangles.size(); f += size_t(flip)) std::swap(m.triangles[f][1], m.triangles[f][2]);
  for (const Vec3f& p : m.positions) m.uv.values.push_back({(p.x + 1) / 2, (p.y + 1) / 2});
  m.uv.index = m.triangles;
  return m;
}

// Sample offsets as the header documents them (1/256 pixel).
std::vector<Vec2d> pattern(int samples) {
  std::vector<Vec2d> p;
  if (samples == 1) p.push_back({0.5, 0.5});
  if (samples == 4) {
    const int ox[4] = {-2, 6, -6, 2}, oy[4] = {-6, -2, 2, 6};
    for (int i = 0; i < 4; ++i) p.push_back({0.5 + ox[i] / 16.0, 0.5 + oy[i] / 16.0});
  }
  if (samples == 16)
    for (int i = 0; i < 16; ++i) p.push_back({(i % 4 + 0.5) / 4, (i / 4 + 0.5) / 4});
  return p;
}

TEST(Render, FillRuleCoversEveryPixelOfATessellatedSquareExactlyOnce) {
  // The square projects to [10.5, 50.5)^2: its boundary runs through pixel centres, and the
  // unjittered grid puts every vertex on a pixel centre and every edge through many of them.
  const Camera cam = front_camera(61, 61, 40, 30.5, 30.5, 2);
  struct Case {
    int n;
    float jitter;
    int flip;
  };
  for (const Case c : {Case{8, 0, 0}, Case{8, 0, 3}, Case{7, 0.35f, 0}, Case{13, 0.45f, 2}}) {
    const Mesh m = grid_square(c.n, c.jitter, c.flip);
    for (int samples : {1, 4, 16}) {
      RenderOptions o;
      o.samples = samples;
      const std::vector<uint32_t> counts = coverage_counts(m, cam, o);
      const std::vector<Vec2d> pat = pattern(samples);
      ASSERT_EQ(counts.size(), size_t(61 * 61) * pat.size());
      size_t wrong = 0, inside = 0;
      for (int y = 0; y < 61; ++y)
        for (int x = 0; x < 61; ++x)
          for (size_t s = 0; s < pat.size(); ++s) {
            const double sx = x + pat[s].x, sy = y + pat[s].y;
            // Top-left rule: the left (x = 10.5) and top (y = 10.5) edges are inside.
            const uint32_t expect = (sx >= 10.5 && sx < 50.5 && sy >= 10.5 && sy < 50.5) ? 1 : 0;
            inside += expect;
            wrong += counts[(size_t(y) * 61 + size_t(x)) * pat.size() + s] != expect;
          }
      EXPECT_EQ(wrong, 0u) << "n=" << c.n << " jitter=" << c.jitter << " samples=" << samples;
      EXPECT_EQ(inside, size_t(40 * 40) * pat.size());
    }
  }
}

TEST(Render, NearestSurfaceWinsWhateverTheOrderAndTiesKeepTheLowerIndex) {
  const Camera cam = front_camera(40, 40, 30, 20, 20, 3);
  Mesh far = grid_square(1, 0, 0, 0.f), near = grid_square(1, 0, 0, 0.5f);
  for (bool near_first : {false, true}) {
    Mesh m = near_first ? near : far;
    const Mesh& second = near_first ? far : near;
    const uint32_t off = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), second.positions.begin(), second.positions.end());
    for (Tri t : second.triangles) m.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    m.uv = {};
    const FaceBuffer fb = render_faces(m, cam);
    const size_t centre = 20 * 40 + 20;
    const bool near_face = near_first ? fb.face[centre] < 2 : fb.face[centre] >= 2;
    EXPECT_TRUE(near_face) << "near_first=" << near_first << " face " << fb.face[centre];
    EXPECT_NEAR(fb.depth[centre], 2.5f, 1e-5f);
  }
  // Two copies of the same square: every pixel keeps the first copy's faces.
  Mesh m = grid_square(2);
  const size_t nf = m.triangles.size();
  for (size_t f = 0; f < nf; ++f) m.triangles.push_back(m.triangles[f]);
  m.uv = {};
  const FaceBuffer fb = render_faces(m, cam);
  size_t hits = 0;
  for (uint32_t f : fb.face)
    if (f != FaceBuffer::kNoFace) {
      ++hits;
      EXPECT_LT(f, nf);
    }
  EXPECT_GT(hits, 300u);
}

TEST(Render, TexturedQuadReproducesItsTextureUprightAtKnownPixels) {
  // 16x16 texture: four quadrant colours, each a checker of 4x4-texel squares with near-black.
  Image tex = make_image(16, 16, 3, PixelType::u8, ColorSpace::srgb);
  const uint8_t quad[4][3] = {{200, 30, 30}, {30, 200, 30}, {30, 30, 200}, {120, 120, 120}};
  auto texel = [&](int x, int y, int c) -> uint8_t {
    if ((x / 4 + y / 4) % 2 == 1) return 10;
    return quad[(y / 8) * 2 + x / 8][c];
  };
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) tex.row<uint8_t>(y)[x * 3 + c] = texel(x, y, c);
  Mesh m = grid_square(1);
  m.materials.push_back({});
  m.materials[0].base_color_texture = 0;
  m.textures.push_back({});
  // The square fills the 64x64 image exactly: 4 pixels per texel.
  const Camera cam = front_camera(64, 64, 64, 32, 32, 2);
  for (int samples : {1, 4}) {
    RenderOptions o;
    o.samples = samples;
    RenderReport r;
    const Image img = render(m, cam, {tex}, o, &r);
    EXPECT_TRUE(r.textured);
    EXPECT_EQ(r.pixels_covered, 64u * 64u);
    ASSERT_EQ(img.channels, 4);
    for (int J = 0; J < 4; ++J)
      for (int I = 0; I < 4; ++I) {
        const int px = 16 * I + 8, py = 16 * J + 8;  // the middle of a 4x4-texel square
        const uint8_t* p = img.row<uint8_t>(py) + px * 4;
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(int(p[c]), int(texel(4 * I + 2, 4 * J + 2, c))) << "pixel " << px << "," << py << " c" << c;
        EXPECT_EQ(p[3], 255);
      }
  }
}

TEST(Render, MinifiedTexturesAreFilteredThroughMipmaps) {
  // A 256x256 one-texel checker on a quad that covers ~29x29 pixels: ~9x9 texels per pixel.
  Image tex = make_image(256, 256, 1, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) tex.row<uint8_t>(y)[x] = (x + y) % 2 ? 255 : 0;
  Mesh m = grid_square(1);
  m.materials.push_back({});
  m.materials[0].base_color_texture = 0;
  m.textures.push_back({});
  const Camera cam = front_camera(32, 32, 29.3, 16, 16, 2);
  RenderOptions o;
  const Image mip = render(m, cam, {tex}, o);
  o.mipmaps = false;
  const Image raw = render(m, cam, {tex}, o);
  int mip_off = 0, raw_min = 255, raw_max = 0;
  for (int y = 3; y < 29; ++y)
    for (int x = 3; x < 29; ++x) {
      const int a = mip.row<uint8_t>(y)[x * 4], b = raw.row<uint8_t>(y)[x * 4];
      mip_off = std::max(mip_off, std::abs(a - 188));  // the mean in linear light: 0.5 -> sRGB 188
      raw_min = std::min(raw_min, b), raw_max = std::max(raw_max, b);
    }
  EXPECT_LE(mip_off, 2);
  EXPECT_GT(raw_max - raw_min, 150);  // bilinear alone aliases
}

TEST(Render, PerspectiveCorrectBarycentricsMatchTheRayPlaneIntersection) {
  const Mesh m = grid_square(2);
  Bounds b = bounds(m);
  const Camera cam = orbit_camera(b, 30, 65, 0.6, 120, 90, 60);  // close and oblique: strong perspective
  const FaceBuffer fb = render_faces(m, cam);
  double max_uv = 0, max_depth = 0, zmin = 1e9, zmax = 0;
  size_t hits = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const size_t i = size_t(y) * size_t(cam.width) + size_t(x);
      if (fb.face[i] == FaceBuffer::kNoFace) continue;
      ++hits;
      const Vec3d o = camera_center(cam), d = *pixel_ray(cam, {x + 0.5, y + 0.5});
      const double t = -o.z / d.z;
      const Vec3d p = o + d * t;
      const double u = (p.x + 1) / 2, v = (p.y + 1) / 2;
      const float b1 = fb.b1[i], b2 = fb.b2[i], b0 = 1 - b1 - b2;
      const size_t f = fb.face[i];
      const Vec2f a = m.uv.at(f, 0), bb = m.uv.at(f, 1), c = m.uv.at(f, 2);
      const double ru = b0 * a.x + b1 * bb.x + b2 * c.x, rv = b0 * a.y + b1 * bb.y + b2 * c.y;
      max_uv = std::max({max_uv, std::abs(ru - u), std::abs(rv - v)});
      const double z = world_to_camera(cam, p).z;
      max_depth = std::max(max_depth, std::abs(fb.depth[i] - z) / z);
      zmin = std::min(zmin, z), zmax = std::max(zmax, z);
    }
  EXPECT_GT(hits, 2000u);
  EXPECT_GT(zmax / zmin, 1.5);     // the test sees real perspective
  EXPECT_LT(max_uv, 1e-5);  // float barycentrics; snapping affects coverage only
  EXPECT_LT(max_depth, 1e-5);
}

// Andrew's monotone chain; counter-clockwise hull.
std::vector<Vec2d> convex_hull(std::vector<Vec2d> p) {
  std::sort(p.begin(), p.end(), [](Vec2d a, Vec2d b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  std::vector<Vec2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

TEST(Render, CubeMaskIsTheConvexHullOfItsProjectedCorners) {
  const Mesh m = test::cube();
  const Camera cam = orbit_camera(bounds(m), 35, 25, 1.0, 97, 83, 40);
  RenderOptions o;
  o.shading = Shading::mask;
  o.background = {0, 0, 0};
  const Image img = render(m, cam, {}, o);
  std::vector<Vec2d> corners;
  for (const Vec3f& p : m.positions) corners.push_back(*project(cam, to_double(p)));
  const std::vector<Vec2d> hull = convex_hull(corners);
  size_t inside = 0, wrong = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Vec2d c{x + 0.5, y + 0.5};
      double dmin = 1e9;  // signed distance to the hull edges (> 0 inside)
      for (size_t i = 0; i < hull.size(); ++i) {
        const Vec2d a = hull[i], e = hull[(i + 1) % hull.size()] - a;
        dmin = std::min(dmin, cross(e, c - a) / std::sqrt(e.x * e.x + e.y * e.y));
      }
      if (std::abs(dmin) < 0.01) continue;  // within snapping distance of the outline
      const uint8_t* p = img.row<uint8_t>(y) + x * 4;
      inside += dmin > 0;
      wrong += (dmin > 0) != (p[3] == 255);
      wrong += (dmin > 0) != (p[0] == 255);
    }
  EXPECT_GT(inside, 1000u);
  EXPECT_EQ(wrong, 0u);
}

TEST(Render, NearPlaneClippingInsideACubeAndOnAGroundPlaneThroughTheCamera) {
  // Inside the unit cube every pixel sees a wall.
  const Mesh cube = test::cube();
  Camera cam = front_camera(50, 40, 20, 25, 20, 0);
  cam.t = {-0.5, 0.5, 0.5};  // centre (0.5, 0.5, 0.5): x_cam = R X + t
  ASSERT_NEAR(camera_center(cam).x, 0.5, 1e-12);
  const FaceBuffer inside = render_faces(cube, cam);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const size_t i = size_t(y) * size_t(cam.width) + size_t(x);
      ASSERT_NE(inside.face[i], FaceBuffer::kNoFace) << "pixel " << x << "," << y;
      // The ray from the centre leaves the cube at t = min_i 0.5 / |d_i|; depth = t * (-d.z).
      const Vec3d d = *pixel_ray(cam, {x + 0.5, y + 0.5});
      const double t = std::min({0.5 / std::abs(d.x), 0.5 / std::abs(d.y), 0.5 / std::abs(d.z)});
      EXPECT_NEAR(inside.depth[i], t * -d.z, 1e-4) << "pixel " << x << "," << y;
    }
  // A 2000 x 2000 ground plane (y = 0) seen from 1 unit above it, looking along -z: it reaches
  // far behind the camera and far off-screen, so it is clipped by the near plane and the guard band.
  Mesh ground;
  ground.positions = {{-1000, 0, -1000}, {1000, 0, -1000}, {1000, 0, 1000}, {-1000, 0, 1000}};
  ground.triangles = {{0, 3, 2}, {0, 2, 1}};
  Camera g = front_camera(64, 48, 40, 32, 24, 0);
  g.t = {0, 1, 0};  // camera at (0, 1, 0)
  ASSERT_NEAR(camera_center(g).y, 1.0, 1e-12);
  RenderReport r;
  RenderOptions o;
  o.shading = Shading::mask;
  const FaceBuffer fb = render_faces(ground, g);
  render(ground, g, {}, o, &r);
  EXPECT_GT(r.triangles_clipped, 0u);
  size_t checked = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const Vec3d d = *pixel_ray(g, {x + 0.5, y + 0.5});
      const size_t i = size_t(y) * size_t(g.width) + size_t(x);
      if (d.y < -0.005) {
        ASSERT_NE(fb.face[i], FaceBuffer::kNoFace) << x << "," << y;
        const double t = 1.0 / -d.y;  // ray length to the plane
        const double z = t * -d.z;  // camera depth: the view direction is world -z
        EXPECT_NEAR(fb.depth[i], z, 1e-4 * z) << x << "," << y;
        ++checked;
      } else if (d.y > 0) {
        ASSERT_EQ(fb.face[i], FaceBuffer::kNoFace) << x << "," << y;
      }
    }
  EXPECT_GT(checked, 1000u);
}

TEST(Render, SupersampledEdgePixelsResolveInLinearLight) {
  // White square whose left edge (x = 10.5) halves pixel 10: 8 of its 16 samples are inside.
  const Camera cam = front_camera(61, 61, 40, 30.5, 30.5, 2);
  RenderOptions o;
  o.shading = Shading::mask;
  o.background = {0, 0, 0};
  o.samples = 16;
  const Image img = render(grid_square(3), cam, {}, o);
  const uint8_t* p = img.row<uint8_t>(30) + 10 * 4;
  const int half = int(std::lround(linear_to_srgb(0.5f) * 255));  // 188, not 128
  EXPECT_EQ(half, 188);
  EXPECT_EQ(int(p[0]), half);
  EXPECT_EQ(int(p[3]), 128);
  EXPECT_EQ(int(img.row<uint8_t>(30)[11 * 4]), 255);
  EXPECT_EQ(int(img.row<uint8_t>(30)[9 * 4]), 0);
  // Transparent: the colour of the covered samples alone.
  o.transparent = true;
  const Image t = render(grid_square(3), cam, {}, o);
  EXPECT_EQ(int(t.row<uint8_t>(30)[10 * 4]), 255);
  EXPECT_EQ(int(t.row<uint8_t>(30)[10 * 4 + 3]), 128);
  EXPECT_EQ(int(t.row<uint8_t>(30)[9 * 4 + 3]), 0);
}

TEST(Render, OrbitCameraConventions) {
  Bounds b{{-1, 0, -2}, {1, 2, 0}};  // centre (0, 1, -1)
  const Vec3d centre{0, 1, -1};
  const Camera c0 = orbit_camera(b, 0, 0, 2.0, 200, 100, 45);
  const Vec3d e0 = camera_center(c0);
  EXPECT_NEAR(e0.x, 0, 1e-9);
  EXPECT_NEAR(e0.y, 1, 1e-9);
  EXPECT_GT(e0.z, -1);  // on the +z side
  const double d0 = length(e0 - centre);
  EXPECT_NEAR(length(camera_center(orbit_camera(b, 0, 0, 1.0, 200, 100, 45)) - centre), d0 / 2, 1e-9);
  const Vec2d pc = *project(c0, centre);
  EXPECT_NEAR(pc.x, 100, 1e-9);
  EXPECT_NEAR(pc.y, 50, 1e-9);
  EXPECT_LT(project(c0, centre + Vec3d{0, 0.1, 0})->y, 50);   // world up is image up
  EXPECT_GT(project(c0, centre + Vec3d{0.1, 0, 0})->x, 100);  // +x is to the right from the front
  const Vec3d e90 = camera_center(orbit_camera(b, 90, 0, 1.0, 200, 100, 45));
  EXPECT_GT(e90.x, 1);
  EXPECT_NEAR(e90.z, -1, 1e-9);
  const Vec3d e45 = camera_center(orbit_camera(b, 0, 45, 1.0, 200, 100, 45));
  EXPECT_NEAR(e45.y - 1, e45.z + 1, 1e-9);  // 45 degrees up
  // At distance factor 1 the bounds just fit: every corner projects inside, one on the border.
  const Camera c1 = orbit_camera(b, 37, 21, 1.0, 200, 100, 45);
  double border = 1e9;
  for (int k = 0; k < 8; ++k) {
    const Vec3d p{k & 1 ? 1. : -1., k & 2 ? 2. : 0., k & 4 ? 0. : -2.};
    const Vec2d q = *project(c1, p);
    EXPECT_TRUE(q.x > -1e-9 && q.x < 200 + 1e-9 && q.y > -1e-9 && q.y < 100 + 1e-9) << k;
    border = std::min({border, q.x, 200 - q.x, q.y, 100 - q.y});
  }
  EXPECT_NEAR(border, 0, 1e-7);
  const std::vector<Camera> tt = turntable_cameras(b, 4, 10, 1.0, 64, 64, 40);
  ASSERT_EQ(tt.size(), 4u);
  EXPECT_GT(camera_center(tt[1]).x, 1);   // 90 degrees: +x
  EXPECT_LT(camera_center(tt[2]).z, -1);  // 180 degrees: -z
  for (const Camera& c : tt) EXPECT_NEAR(length(camera_center(c) - centre), length(camera_center(tt[0]) - centre), 1e-9);
  // Two rings: 2 x 3 views, ring after ring, one distance for all.
  const std::vector<Camera> rings = turntable_cameras(b, 3, std::vector<double>{0, 60}, 1.0, 64, 64, 40);
  ASSERT_EQ(rings.size(), 6u);
  const double r0 = length(camera_center(rings[0]) - centre);
  for (size_t i = 0; i < 6; ++i) {
    const Vec3d e = camera_center(rings[i]) - centre;
    EXPECT_NEAR(length(e), r0, 1e-9);
    EXPECT_NEAR(e.y / length(e), i < 3 ? 0.0 : std::sin(60 * M_PI / 180), 1e-9) << i;
  }
}

TEST(Render, ShadedAndNormalModesOnASphere) {
  const Mesh s = test::icosphere(4);
  const Camera cam = front_camera(101, 101, 100, 50.5, 50.5, 3);
  RenderOptions o;
  o.shading = Shading::normals;
  const Image n = render(s, cam, {}, o);
  const uint8_t* c = n.row<uint8_t>(50) + 50 * 4;  // the sphere's front pole: n = (0, 0, 1)
  EXPECT_NEAR(c[0], 128, 2);
  EXPECT_NEAR(c[1], 128, 2);
  EXPECT_NEAR(c[2], 255, 1);
  const uint8_t* top = n.row<uint8_t>(35) + 50 * 4;  // above the pole: n.y > 0
  EXPECT_GT(top[1], 150);
  o.shading = Shading::shaded;
  o.background = {0, 0, 0};
  const Image sh = render(s, cam, {}, o);
  // Lit from the camera: the middle is bright, the limb darker but above the ambient floor.
  const int mid = sh.row<uint8_t>(50)[50 * 4];
  const int limb = sh.row<uint8_t>(50)[(50 + 31) * 4];
  EXPECT_GT(mid, 200);
  EXPECT_LT(limb, mid);
  EXPECT_GT(limb, int(std::lround(linear_to_srgb(0.8f * 0.2f) * 255)) - 1);
}

TEST(Render, LitModeBendsTheNormalByTheNormalMapInTheTangentFrame) {
  // A white square in the z = 0 plane (u along +x, v along +y) seen from +z, lit from a world
  // direction with ambient 0: the pixel is the Lambert term of the normal-mapped normal.
  Image white = make_image(1, 1, 3, PixelType::u8, ColorSpace::srgb);
  std::fill(white.data.begin(), white.data.end(), uint8_t(255));
  auto normal_map = [](float x, float y) {
    Image nm = make_image(4, 4, 3, PixelType::u8, ColorSpace::linear);
    const float z = std::sqrt(std::max(0.f, 1 - x * x - y * y));
    for (size_t i = 0; i < nm.data.size(); i += 3) {
      nm.data[i] = uint8_t(std::lround((x * 0.5f + 0.5f) * 255));
      nm.data[i + 1] = uint8_t(std::lround((y * 0.5f + 0.5f) * 255));
      nm.data[i + 2] = uint8_t(std::lround((z * 0.5f + 0.5f) * 255));
    }
    return nm;
  };
  Mesh m = grid_square(2);
  m.materials.push_back({});
  m.materials[0].base_color_texture = 0;
  m.materials[0].normal_texture = 1;
  m.textures.resize(2);
  const Camera cam = front_camera(32, 32, 32, 16, 16, 2);
  RenderOptions o;
  o.shading = Shading::lit;
  o.headlight = false;
  o.ambient = 0;
  auto lambert_at_centre = [&](float nx, float ny, Vec3f light) {
    o.light_direction = light;
    const Image img = render(m, cam, {white, normal_map(nx, ny)}, o);
    return srgb_to_linear(img.row<uint8_t>(16)[16 * 4] / 255.f);
  };
  const float s = std::sqrt(0.5f);
  EXPECT_NEAR(lambert_at_centre(0, 0, {1, 0, 1}), s, 0.02);              // flat map: n = +z
  EXPECT_NEAR(lambert_at_centre(0.6f, 0, {1, 0, 1}), 1.4f * s, 0.03);    // tilted towards +u = +x
  EXPECT_NEAR(lambert_at_centre(-0.6f, 0, {1, 0, 1}), 0.2f * s, 0.03);   // away from the light
  EXPECT_NEAR(lambert_at_centre(0, 0.6f, {0, 1, 1}), 1.4f * s, 0.03);    // +y of the map = +v = +y
  EXPECT_NEAR(lambert_at_centre(0, -0.6f, {0, 1, 1}), 0.2f * s, 0.03);
  // textured mode ignores the normal map and the light.
  o.shading = Shading::textured;
  const Image flat = render(m, cam, {white, normal_map(-0.6f, 0)}, o);
  EXPECT_EQ(flat.row<uint8_t>(16)[16 * 4], 255);
}

// Issue 17: lit mode previews a bake: the occlusion map (red channel, linear data, x strength)
// multiplies the ambient term only, with or without a normal map.
TEST(Render, LitModeDarkensTheAmbientTermByTheOcclusionMap) {
  Image white = make_image(1, 1, 3, PixelType::u8, ColorSpace::srgb);
  std::fill(white.data.begin(), white.data.end(), uint8_t(255));
  Image ao = make_image(4, 4, 1, PixelType::u8, ColorSpace::linear);
  std::fill(ao.data.begin(), ao.data.end(), uint8_t(51));  // 0.2
  Image tilted = make_image(4, 4, 3, PixelType::u8, ColorSpace::linear);  // n = (0.6, 0, 0.8) in (t, b, n)
  for (size_t i = 0; i < tilted.data.size(); i += 3) tilted.data[i] = 204, tilted.data[i + 1] = 128, tilted.data[i + 2] = 230;
  Mesh m = grid_square(2);
  m.materials.push_back({});
  m.materials[0].base_color_texture = 0;
  m.materials[0].occlusion_texture = 1;
  m.textures.resize(3);
  const Camera cam = front_camera(32, 32, 32, 16, 16, 2);
  RenderOptions o;
  o.shading = Shading::lit;
  o.headlight = false;
  o.ambient = 0.5f;
  o.light_direction = {0, 0, 1};
  auto centre = [&](const Mesh& mesh) {
    const Image img = render(mesh, cam, {white, ao, tilted}, o);
    return srgb_to_linear(img.row<uint8_t>(16)[16 * 4] / 255.f);
  };
  Mesh plain = m;
  plain.materials[0].occlusion_texture = -1;
  EXPECT_NEAR(centre(plain), 1.f, 0.01);              // 0.5 ambient + 0.5 x Lambert 1
  EXPECT_NEAR(centre(m), 0.5f * 0.2f + 0.5f, 0.01);   // ambient x occlusion
  m.materials[0].occlusion_strength = 0.5f;
  EXPECT_NEAR(centre(m), 0.5f * 0.6f + 0.5f, 0.01);   // 1 + 0.5 (0.2 - 1)
  m.materials[0].occlusion_strength = 1.f;
  m.materials[0].normal_texture = 2;                   // both maps: Lambert 0.8 from the bent normal
  EXPECT_NEAR(centre(m), 0.5f * 0.2f + 0.5f * 0.8f, 0.02);
  o.shading = Shading::textured;                       // unlit: neither map
  EXPECT_NEAR(centre(m), 1.f, 0.01);
}

TEST(Render, VertexColoursWhenThereIsNoTexture) {
  Mesh m = grid_square(2);
  m.uv = {};
  m.colors.assign(m.positions.size(), Vec4f{1.f, 0.5f, 0.f, 1.f});
  RenderReport r;
  const Image img = render(m, front_camera(32, 32, 32, 16, 16, 2), {}, {}, &r);
  EXPECT_TRUE(r.textured);
  const uint8_t* p = img.row<uint8_t>(16) + 16 * 4;
  EXPECT_EQ(p[0], 255);
  EXPECT_EQ(p[1], 128);  // sRGB 0.5 in, sRGB 0.5 out (the filtering happened in linear)
  EXPECT_EQ(p[2], 0);
  // No colour source at all: textured falls back to shaded.
  m.colors.clear();
  render(m, front_camera(32, 32, 32, 16, 16, 2), {}, {}, &r);
  EXPECT_FALSE(r.textured);
}

TEST(Render, RejectsBadSamplesAndCameras) {
  const Mesh m = test::cube();
  RenderOptions o;
  o.samples = 3;
  EXPECT_NE(test::error_of([&] { render(m, front_camera(8, 8, 8, 4, 4, 3), {}, o); }).find("samples"), std::string::npos);
  EXPECT_NE(test::error_of([&] { render(m, front_camera(0, 8, 8, 4, 4, 3)); }).find("size"), std::string::npos);
  Camera nan = front_camera(8, 8, 8, 4, 4, 3);
  nan.fx = std::nan("");
  EXPECT_NE(test::error_of([&] { render(m, nan); }), "no error");
}

TEST(Render, DeterministicAcrossThreadCountsAndThroughSavedCameras) {
  const std::string path = std::string(TEXFORGE_SOURCE_DIR) + "/data/spot/spot.obj";
  const Mesh spot = io::read_mesh(path);
  std::vector<Image> tex;
  for (const Texture& t : spot.textures) tex.push_back(io::read_image(t.path));
  const Camera cam = orbit_camera(bounds(spot), 30, 20, 1.0, 192, 160, 40);
  RenderOptions o;
  o.samples = 4;
  RenderReport r;
  const Image all = render(spot, cam, tex, o, &r);
  EXPECT_TRUE(r.textured);
  EXPECT_GT(r.pixels_covered, 192u * 160u / 8);
  Image one;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = render(spot, cam, tex, o);
  }
  EXPECT_EQ(all.data, one.data);
  // Cameras written as texforge JSON and read back (without the images) render the same image.
  const auto dir = test::temp_dir("render-cams");
  io::CameraSet set;
  set.views.push_back({"000.png", (dir / "images" / "000.png").string(), cam});
  io::write_cameras(set, (dir / "cameras.json").string(), io::CameraFormat::json);
  EXPECT_NE(test::error_of([&] { io::read_cameras((dir / "cameras.json").string()); }).find("not found"), std::string::npos);
  io::CameraReadOptions ro;
  ro.require_images = false;
  const io::CameraSet back = io::read_cameras((dir / "cameras.json").string(), "", ro);
  ASSERT_EQ(back.views.size(), 1u);
  EXPECT_EQ(back.views[0].image_path, "");
  EXPECT_EQ(render(spot, back.views[0].camera, tex, o).data, all.data);
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

// Independent check against Blender: mvtex's spot_A_clean photos are Cycles renders (unlit
// emission of the texture, 16 samples, black background, JPEG q92) of the same Spot with known
// cameras, and its masks are Cycles' alpha. Our textured render of the bundled Spot from those
// cameras must match them: silhouette IoU and PSNR (JPEG noise bounds it).
TEST(Render, MatchesBlenderRendersOfTheSameScene) {
  TEXFORGE_REQUIRE_SHARED(scene, "mvtex/spot_A_clean/scene.json");
  const Mesh spot = io::read_mesh(std::string(TEXFORGE_SOURCE_DIR) + "/data/spot/spot.obj");
  std::vector<Image> tex;
  for (const Texture& t : spot.textures) tex.push_back(io::read_image(t.path));
  const io::CameraSet set = io::read_cameras(scene);
  RenderOptions o;
  o.samples = 16;
  o.background = {0, 0, 0};
  const std::filesystem::path dir = std::filesystem::path(scene).parent_path();
  for (size_t i = 0; i < set.views.size(); i += 8) {
    const io::CameraView& v = set.views[i];
    const Image r = render(spot, v.camera, tex, o);
    const Image photo = io::read_image(v.image_path);
    const Image mask = io::read_image((dir / "masks" / (v.name + ".png")).string());
    ASSERT_EQ(photo.width, r.width);
    ASSERT_EQ(mask.channels, 1);
    size_t inter = 0, uni = 0;
    double se = 0;
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x) {
        const uint8_t* p = r.row<uint8_t>(y) + x * 4;
        const uint8_t* q = photo.row<uint8_t>(y) + x * photo.channels;
        const bool a = p[3] >= 128, b = mask.row<uint8_t>(y)[x] >= 128;
        inter += a && b, uni += a || b;
        for (int c = 0; c < 3; ++c) se += (double(p[c]) - q[c]) * (double(p[c]) - q[c]);
      }
    const double iou = double(inter) / double(uni);
    const double psnr = 10 * std::log10(255.0 * 255.0 / (se / (3.0 * r.width * r.height)));
    EXPECT_GT(iou, 0.998) << v.name;  // measured 0.9989-0.9992
    EXPECT_GT(psnr, 38.5) << v.name;  // measured 39.4-40.4 dB
  }
}

}  // namespace
}  // namespace texforge
