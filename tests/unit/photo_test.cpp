// Photo texturing on a synthetic scene with exactly known colours: a unit sphere whose colour is a
// smooth function of position, photographed (ray cast here) by a ring of pinhole cameras; the
// texture must reproduce the function on the atlas. Plus MRF/angle selection, outlier rejection
// of an occluded photo, seam levelling of exposure differences, and bad input.
#include <gtest/gtest.h>

#include <atomic>

#include <cmath>
#include <cstring>
#include <mutex>

#include "core/tangents.hpp"
#include "photo/photo.hpp"
#include "photo/photo_impl.hpp"
#include "raycast/raycast.hpp"
#include "test_util.hpp"
#include "raster/texels.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {
namespace {

// The surface colour (sRGB in [0,1]) at p.
Vec3f truth(Vec3f p) { return {0.5f + 0.4f * p.x, 0.5f + 0.35f * p.y, 0.5f + 0.3f * p.z}; }

// A camera at `eye` looking at the origin, y down in the image.
Camera look_at(Vec3d eye, int size) {
  Camera c;
  c.width = c.height = size;
  c.fx = c.fy = size * 1.2;
  c.cx = c.cy = size / 2.0;
  auto norm = [](Vec3d v) { const double l = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); return Vec3d{v.x / l, v.y / l, v.z / l}; };
  auto crs = [](Vec3d a, Vec3d b) { return Vec3d{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; };
  const Vec3d z = norm({-eye.x, -eye.y, -eye.z});
  Vec3d up{0, 0, 1};
  if (std::fabs(z.z) > 0.95) up = {0, 1, 0};
  const Vec3d x = norm(crs(z, up)), y = crs(z, x);
  c.R = {x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z};
  c.t = {-(x.x * eye.x + x.y * eye.y + x.z * eye.z), -(y.x * eye.x + y.y * eye.y + y.z * eye.z),
         -(z.x * eye.x + z.y * eye.y + z.z * eye.z)};
  return c;
}

// Renders `mesh` with the colour function (times `gain`) from `cam`: one ray per pixel centre.
PhotoView photograph(const Mesh& mesh, const RayCaster& rays, const Camera& cam, float gain, std::string name) {
  PhotoView v;
  v.name = std::move(name);
  v.camera = cam;
  v.image = make_image(cam.width, cam.height, 3, PixelType::u8, ColorSpace::srgb);
  const Vec3d C = camera_center(cam);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const auto d = pixel_ray(cam, {x + 0.5, y + 0.5});
      const Vec3f org{float(C.x), float(C.y), float(C.z)}, dir{float(d->x), float(d->y), float(d->z)};
      const RayCaster::Hit h = rays.intersect(org, dir, 100.f);
      if (!h.valid()) continue;
      const Vec3f p = org + dir * h.t;
      const Vec3f c = truth(p);
      uint8_t* px = v.image.row<uint8_t>(y) + 3 * x;
      px[0] = uint8_t(std::lround(255.f * std::clamp(c.x * gain, 0.f, 1.f)));
      px[1] = uint8_t(std::lround(255.f * std::clamp(c.y * gain, 0.f, 1.f)));
      px[2] = uint8_t(std::lround(255.f * std::clamp(c.z * gain, 0.f, 1.f)));
    }
  return v;
}

struct Scene {
  Mesh mesh = test::icosphere(3);
  std::vector<PhotoView> views;
  explicit Scene(int n_views = 10, int size = 160, std::vector<float> gains = {}) {
    unwrap(mesh);
    const RayCaster rays(mesh);
    for (int i = 0; i < n_views; ++i) {
      const double a = 2 * 3.14159265358979 * i / n_views, e = (i % 2 ? 0.5 : -0.4);
      const Vec3d eye{4 * std::cos(a) * std::cos(e), 4 * std::sin(a) * std::cos(e), 4 * std::sin(e)};
      views.push_back(photograph(mesh, rays, look_at(eye, size), gains.empty() ? 1.f : gains[i % gains.size()],
                                 "view" + std::to_string(i)));
    }
  }
};

// Mean and max |texture - truth| (8-bit levels) over texels that show a face (centre samples).
std::pair<double, double> texture_error(const Mesh& mesh, const Image& tex) {
  double sum = 0, worst = 0;
  uint64_t n = 0;
  std::mutex mu;
  for_each_texel_tile(mesh, tex.width, tex.height, 1, [&](const TexelTile& tile) {
    double s = 0, w = 0;
    uint64_t k = 0;
    for (size_t i = 0; i < tile.texel.size(); ++i) {
      const TexelSample& smp = tile.samples[tile.start[i]];
      const Tri& t = mesh.triangles[smp.face];
      const float w0 = 1 - smp.w1 - smp.w2;
      const Vec3f p = mesh.positions[t[0]] * w0 + mesh.positions[t[1]] * smp.w1 + mesh.positions[t[2]] * smp.w2;
      const Vec3f c = truth(p);
      const uint8_t* q = tex.data.data() + size_t(tile.texel[i]) * 3;
      const double e = (std::fabs(q[0] - 255.0 * c.x) + std::fabs(q[1] - 255.0 * c.y) + std::fabs(q[2] - 255.0 * c.z)) / 3;
      s += e, w = std::max(w, e), ++k;
    }
    std::lock_guard lock(mu);
    sum += s, worst = std::max(worst, w), n += k;
  });
  return {sum / double(n), worst};
}

// Photos decoded on demand (PhotoView::load, what the CLI does) give the same texture byte for
// byte as photos in memory, with and without lens distortion (crops cover every pixel the
// samples read), and each photo is decoded twice at most (visibility, then its crop).
TEST(Photo, OnDemandPhotosGiveTheSameTexture) {
  for (const bool distorted : {false, true}) {
    Scene s(8, 160);
    if (distorted) {
      const RayCaster rays(s.mesh);
      for (PhotoView& v : s.views) {
        Camera c = v.camera;
        c.k1 = -0.15, c.k2 = 0.05, c.p1 = 1e-3;
        v = photograph(s.mesh, rays, c, 1.f, v.name);
      }
    }
    PhotoTextureOptions o;
    o.resolution = 256;
    const Image in_memory = texture_from_photos(s.mesh, s.views, o);
    std::vector<PhotoView> lazy = s.views;
    std::atomic<int> loads{0};
    for (size_t i = 0; i < lazy.size(); ++i) {
      lazy[i].image = Image{};
      lazy[i].load = [&s, &loads, i](Image& image, Image& mask) {
        ++loads;
        image = s.views[i].image;
        mask = Image{};
      };
    }
    PhotoTextureReport r;
    const Image on_demand = texture_from_photos(s.mesh, lazy, o, &r);
    EXPECT_TRUE(on_demand.data == in_memory.data) << (distorted ? "distorted" : "pinhole");
    EXPECT_GE(loads.load(), int(lazy.size()));
    EXPECT_LE(loads.load(), 2 * int(lazy.size()));
    // A loader's error reaches the caller.
    lazy[3].load = [](Image&, Image&) { throw Error("view3.jpg", "cannot decode image: corrupt"); };
    EXPECT_THROW(texture_from_photos(s.mesh, lazy, o), Error);
  }
}

TEST(Photo, TextureReproducesTheSurfaceColours) {
  Scene s;
  PhotoTextureOptions o;
  o.resolution = 256;
  PhotoTextureReport r;
  const Image tex = texture_from_photos(s.mesh, s.views, o, &r);
  ASSERT_EQ(tex.width, 256);
  EXPECT_EQ(r.faces, s.mesh.triangles.size());
  EXPECT_LT(r.faces_unseen, r.faces / 50);  // the poles may be unseen
  EXPECT_LE(r.energy_final, r.energy_initial);
  const auto [mean, worst] = texture_error(s.mesh, tex);
  EXPECT_LT(mean, 1.5) << "mean abs error (8-bit levels)";
  EXPECT_LT(worst, 25.0);
  uint32_t used = 0;
  for (uint32_t n : r.faces_per_view) used += n > 0;
  EXPECT_GE(used, 6u);
}

TEST(Photo, AngleRuleAlsoReproducesTheColours) {
  Scene s;
  PhotoTextureOptions o;
  o.resolution = 256;
  o.selection = ViewSelection::angle;
  const Image tex = texture_from_photos(s.mesh, s.views, o);
  EXPECT_LT(texture_error(s.mesh, tex).first, 1.5);
}

TEST(Photo, MrfSmoothsASaltAndPepperLabeling) {
  // Every face sees three views with random qualities: the best view per face is noise; the MRF
  // must join faces into patches (far fewer seams) at a lower energy.
  const Mesh m = test::icosphere(3);
  photo_impl::Candidates c;
  c.start.push_back(0);
  uint32_t state = 12345;
  auto rnd = [&] { state = state * 1664525u + 1013904223u; return float(state >> 8) / 16777216.f; };
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (uint32_t v = 0; v < 3; ++v) c.list.push_back({v, 0.5f + 0.5f * rnd(), {0, 0, 0}});
    c.start.push_back(uint32_t(c.list.size()));
  }
  const std::vector<uint32_t> adj = photo_impl::face_adjacency(m);
  auto seams = [&](const std::vector<uint32_t>& l) {
    int n = 0;
    for (size_t f = 0; f < l.size(); ++f)
      for (int k = 0; k < 3; ++k)
        if (adj[3 * f + k] > f && adj[3 * f + k] != photo_impl::kNoFace && l[adj[3 * f + k]] != l[f]) ++n;
    return n;
  };
  const photo_impl::Labeling greedy = photo_impl::select_views_mrf(c, adj, 0.f);
  const photo_impl::Labeling mrf = photo_impl::select_views_mrf(c, adj, 0.3f);
  EXPECT_LT(seams(mrf.label), seams(greedy.label) / 4) << seams(mrf.label) << " vs " << seams(greedy.label);
  EXPECT_LT(mrf.energy_final, 0.5 * mrf.energy_initial);
  for (uint32_t l : mrf.label) EXPECT_TRUE(l >= 1 && l <= 3);
}

// Poisson blending on a strip: seam texels in column 0 with correction d, one patch 3 rows high
// (Neumann above and below), strip width w: the harmonic correction is the 1D solution, linear
// from d at the seam to 0 at column w + 1; the texels of another patch are untouched.
TEST(Photo, SeamBlendingIsHarmonicInsideThePatch) {
  const int W = 16, H = 4, w = 5;
  Image tex = make_image(W, H, 3, PixelType::u8, ColorSpace::srgb);
  std::fill(tex.data.begin(), tex.data.end(), uint8_t(128));
  std::vector<uint16_t> patch(size_t(W) * H, 1);
  for (int x = 0; x < W; ++x) patch[size_t(3) * W + x] = 2;  // row 3: another view
  std::vector<photo_impl::SeamTexel> seams;
  const float d = 0.1f;  // linear RGB
  for (int y = 0; y < 3; ++y) seams.push_back({uint32_t(y * W), {d, d, -d}});
  const size_t changed = photo_impl::blend_seams(tex, patch, seams, w);
  EXPECT_EQ(changed, size_t(3 * (w + 1)));
  const float base = srgb_to_linear(128 / 255.f);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x <= w + 2; ++x) {
      const float expect = x <= w ? d * (1.f - float(x) / float(w + 1)) : 0.f;
      const uint8_t* p = tex.row<uint8_t>(y) + 3 * x;
      // 8-bit rounding: half a level of sRGB is under 0.003 in linear at this grey.
      EXPECT_NEAR(srgb_to_linear(p[0] / 255.f) - base, expect, 3e-3f) << x << "," << y;
      EXPECT_NEAR(srgb_to_linear(p[2] / 255.f) - base, -expect, 3e-3f) << x << "," << y;
    }
  for (int x = 0; x < W; ++x) EXPECT_EQ(tex.row<uint8_t>(3)[3 * x], 128);
  for (uint16_t p : patch) EXPECT_LT(p, 3);  // marks cleared
}

// Photos with different exposures: after global levelling a small jump stays at seams; local
// blending makes neighbouring texels agree more (less squared difference between 4-neighbours
// inside charts), without moving the texture away from the truth.
TEST(Photo, SeamBlendingReducesTheJumpsLeftByLevelling) {
  Scene s(10, 160, {1.f, 0.8f, 1.15f, 0.9f});
  PhotoTextureOptions o;
  o.resolution = 256;
  o.normalize_exposure = false;  // what levelling leaves, blending alone
  o.seam_blend = 0;
  const Image off = texture_from_photos(s.mesh, s.views, o);
  o.seam_blend = 6;
  PhotoTextureReport r;
  const Image on = texture_from_photos(s.mesh, s.views, o, &r);
  EXPECT_GT(r.texels_blended, 500u);
  // Colour jump across every mesh edge: the texture just inside each of the two faces, near the
  // edge midpoint (label seams and chart borders included; elsewhere it is the smooth truth).
  const std::vector<uint32_t> adj = photo_impl::face_adjacency(s.mesh);
  auto jumps = [&](const Image& tex) {
    auto at = [&](size_t f, int a, int b) {  // texel near the midpoint of corners a, b of face f
      Vec2f uv{0, 0};
      for (int k = 0; k < 3; ++k) uv = uv + s.mesh.uv.at(f, k) * (k == a || k == b ? 0.45f : 0.1f);
      const int x = std::clamp(int(uv.x * 256), 0, 255), y = std::clamp(int((1 - uv.y) * 256), 0, 255);
      return tex.row<uint8_t>(y) + 3 * x;
    };
    double e = 0;
    for (size_t f = 0; f < s.mesh.triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const uint32_t g = adj[3 * f + k];
        if (g == photo_impl::kNoFace || g < f) continue;
        const uint32_t va = s.mesh.triangles[f][k], vb = s.mesh.triangles[f][(k + 1) % 3];
        int ga = -1, gb = -1;
        for (int c = 0; c < 3; ++c) {
          if (s.mesh.triangles[g][c] == va) ga = c;
          if (s.mesh.triangles[g][c] == vb) gb = c;
        }
        const uint8_t *p = at(f, k, (k + 1) % 3), *q = at(g, ga, gb);
        for (int c = 0; c < 3; ++c) e += std::pow(double(p[c]) - q[c], 2);
      }
    return e;
  };
  EXPECT_LT(jumps(on), 0.8 * jumps(off)) << jumps(on) << " vs " << jumps(off);
  std::printf("edge jumps: blended %.0f, levelled only %.0f\n", jumps(on), jumps(off));
  const auto [mean_off, worst_off] = texture_error(s.mesh, off);
  const auto [mean_on, worst_on] = texture_error(s.mesh, on);
  EXPECT_LT(mean_on, mean_off + 0.5) << mean_on << " vs " << mean_off;
}

TEST(Photo, OccludedPhotoIsRejectedAsAnOutlier) {
  Scene s;
  // Paint a red blob over the middle of photo 0 (a moving occluder the mesh does not have).
  Image& img = s.views[0].image;
  for (int y = 50; y < 110; ++y)
    for (int x = 50; x < 110; ++x) {
      uint8_t* p = img.row<uint8_t>(y) + 3 * x;
      p[0] = 255, p[1] = 0, p[2] = 0;
    }
  PhotoTextureOptions o;
  o.resolution = 256;
  PhotoTextureReport r;
  const Image with = texture_from_photos(s.mesh, s.views, o, &r);
  EXPECT_GT(r.rejected_candidates, 10u);
  o.outlier_rejection = false;
  const Image without = texture_from_photos(s.mesh, s.views, o);
  EXPECT_LT(texture_error(s.mesh, with).first, 2.5);
  EXPECT_GT(texture_error(s.mesh, without).first, texture_error(s.mesh, with).first);
}

TEST(Photo, SeamLevellingEvensOutExposureDifferences) {
  Scene s(10, 160, {0.88f, 1.12f});  // +-12% exposure, as mvtex's scene B
  PhotoTextureOptions o;
  o.resolution = 256;
  o.normalize_exposure = false;  // levelling alone
  o.seam_blend = 0;
  o.level_seams = false;
  const Image raw = texture_from_photos(s.mesh, s.views, o);
  o.level_seams = true;
  const Image level = texture_from_photos(s.mesh, s.views, o);
  // Neighbouring texels of the same chart differ by little on a smooth colour field; exposure
  // seams make jumps. Count large jumps between horizontal neighbours that both show a face.
  std::vector<uint8_t> covered(size_t(256) * 256, 0);
  for_each_texel_tile(s.mesh, 256, 256, 1, [&](const TexelTile& t) {
    for (uint32_t i : t.texel) covered[i] = 1;
  });
  auto jumps = [&](const Image& im) {
    int n = 0;
    for (int y = 0; y < 256; ++y)
      for (int x = 0; x + 1 < 256; ++x) {
        const size_t i = size_t(y) * 256 + x;
        if (!covered[i] || !covered[i + 1]) continue;
        const uint8_t *a = im.data.data() + 3 * i, *b = a + 3;
        if (std::abs(int(a[0]) - int(b[0])) + std::abs(int(a[1]) - int(b[1])) + std::abs(int(a[2]) - int(b[2])) > 24) ++n;
      }
    return n;
  };
  EXPECT_LT(jumps(level), jumps(raw) / 2) << jumps(level) << " vs " << jumps(raw);
}

// Photos whose exposures scatter around the truth (gains with mean and median 1, plus a bias):
// normalizing each photo towards the consensus brings the texture closer to the true colours
// than levelling seams alone, and makes seams nearly vanish before levelling.
TEST(Photo, ExposureNormalizationRecoversTheConsensusColours) {
  Scene s(10, 160, {1.2f, 0.8f, 1.0f, 1.1f, 0.9f});
  PhotoTextureOptions o;
  o.resolution = 256;
  o.normalize_exposure = false;
  const Image levelled = texture_from_photos(s.mesh, s.views, o);
  o.normalize_exposure = true;
  const Image normalized = texture_from_photos(s.mesh, s.views, o);
  const auto [mean_l, worst_l] = texture_error(s.mesh, levelled);
  const auto [mean_n, worst_n] = texture_error(s.mesh, normalized);
  std::printf("mean |texture - truth|: levelled %.2f, normalized %.2f (8-bit levels)\n", mean_l, mean_n);
  EXPECT_LT(mean_n, 0.7 * mean_l);
  EXPECT_LT(mean_n, 4.0);
  // The corrections themselves: a photo 20% too bright gets a gain of about 1/1.2 in sRGB terms
  // (the photos here are scaled in sRGB-encoded values, as a camera's exposure would).
  photo_impl::Candidates cand;
  cand.start.push_back(0);
  for (int f = 0; f < 200; ++f) {
    const float base = 0.05f + 0.75f * float(f) / 200.f;  // sRGB, unclipped in every photo
    for (uint32_t v = 0; v < 3; ++v) {
      const float g = v == 0 ? 1.2f : (v == 1 ? 0.9f : 1.f);
      const float sv = std::clamp(g * base, 0.f, 1.f);
      cand.list.push_back({v, 1.f, Vec3f{1, 1, 1} * srgb_to_linear(sv)});
    }
    cand.start.push_back(uint32_t(cand.list.size()));
  }
  const auto corr = photo_impl::estimate_exposure(cand, 3);
  EXPECT_NEAR(corr[0].gain[0], 1.f / 1.2f, 0.06f);
  EXPECT_NEAR(corr[1].gain[1], 1.f / 0.9f, 0.06f);
  EXPECT_NEAR(corr[2].gain[2], 1.f, 0.03f);
  for (const auto& c : corr) EXPECT_NEAR(c.bias[0], 0.f, 0.04f);
}

// One photo sees about a third of the sphere; the rest gets a fill. With the surface fill every
// unseen texel takes about the colour of the nearest seen surface point (the truth there), so it
// is far closer to that than the atlas fill's nearest texel in UV space (which can come from an
// unrelated chart beyond a gutter); the colour fill paints exactly the given colour; the seen
// texels and the report's unseen area are the same in all three.
TEST(Photo, UnseenHalfOfASphereTakesTheNearestSeenColourAlongTheSurface) {
  Scene s(1, 200);
  PhotoTextureOptions o;
  o.resolution = 256;
  o.unseen_fill = UnseenFill::color;
  o.fill_color = {1.f, 0.f, 1.f};  // magenta: no truth colour is near it
  PhotoTextureReport rc, rs, ra;
  const Image col = texture_from_photos(s.mesh, s.views, o, &rc);
  o.unseen_fill = UnseenFill::surface;
  const Image surf = texture_from_photos(s.mesh, s.views, o, &rs);
  o.unseen_fill = UnseenFill::atlas;
  const Image atlas = texture_from_photos(s.mesh, s.views, o, &ra);
  EXPECT_EQ(rc.texels_unseen, rs.texels_unseen);
  EXPECT_EQ(rc.faces_unseen, ra.faces_unseen);
  EXPECT_GT(rs.area_unseen, 0.5 * rs.area);
  EXPECT_LT(rs.area_unseen, 0.8 * rs.area);
  EXPECT_NEAR(rs.area, 4 * 3.14159265, 0.2);
  // Texel centres: surface point, face, and whether it got the colour fill.
  struct T { uint32_t texel; Vec3f p; bool unseen; };
  std::vector<T> texels;
  std::vector<uint8_t> seen_vertex(s.mesh.positions.size(), 0);
  std::mutex mu;
  for_each_texel_tile(s.mesh, 256, 256, 1, [&](const TexelTile& tile) {
    std::lock_guard lock(mu);
    for (size_t i = 0; i < tile.texel.size(); ++i) {
      const TexelSample& smp = tile.samples[tile.start[i]];
      const Tri& t = s.mesh.triangles[smp.face];
      const Vec3f p = s.mesh.positions[t[0]] * (1 - smp.w1 - smp.w2) + s.mesh.positions[t[1]] * smp.w1 + s.mesh.positions[t[2]] * smp.w2;
      const uint8_t* q = col.data.data() + size_t(tile.texel[i]) * 3;
      const bool unseen = q[0] == 255 && q[1] == 0 && q[2] == 255;
      texels.push_back({tile.texel[i], p, unseen});
      if (!unseen)
        for (uint32_t v : t) seen_vertex[v] = 1;
    }
  });
  double err_surface = 0, err_atlas = 0;
  size_t n_unseen = 0, same_seen = 0, n_seen = 0;
  for (const T& t : texels) {
    if (!t.unseen) {
      ++n_seen;
      same_seen += std::memcmp(surf.data.data() + size_t(t.texel) * 3, col.data.data() + size_t(t.texel) * 3, 3) == 0;
      continue;
    }
    // The truth at the nearest seen vertex (straight-line nearest: on a sphere the same one as along the surface).
    float best = INFINITY;
    Vec3f ref{0, 0, 0};
    for (size_t v = 0; v < seen_vertex.size(); ++v)
      if (seen_vertex[v]) {
        const Vec3f d = s.mesh.positions[v] - t.p;
        if (dot(d, d) < best) best = dot(d, d), ref = truth(s.mesh.positions[v]);
      }
    auto err = [&](const Image& im) {
      const uint8_t* q = im.data.data() + size_t(t.texel) * 3;
      return (std::fabs(q[0] - 255.0 * ref.x) + std::fabs(q[1] - 255.0 * ref.y) + std::fabs(q[2] - 255.0 * ref.z)) / 3;
    };
    err_surface += err(surf), err_atlas += err(atlas), ++n_unseen;
  }
  ASSERT_GT(n_unseen, texels.size() / 3);
  EXPECT_EQ(same_seen, n_seen);
  err_surface /= double(n_unseen), err_atlas /= double(n_unseen);
  std::printf("unseen texels %zu: mean error vs the nearest seen colour: surface fill %.2f, atlas fill %.2f levels\n",
              n_unseen, err_surface, err_atlas);
  // Measured: 15.7 (surface) vs 37.4 (atlas) levels; the truth spans about +-100 levels over the sphere.
  EXPECT_LT(err_surface, 20.0);
  EXPECT_LT(err_surface, 0.6 * err_atlas);
}

TEST(Photo, BadInputIsRejected) {
  Scene s(2, 32);
  PhotoTextureOptions o;
  o.resolution = 32;
  EXPECT_NE(test::error_of([&] { texture_from_photos(s.mesh, {}, o); }).find("no photos"), std::string::npos);
  Mesh no_uv = s.mesh;
  no_uv.uv = {};
  EXPECT_NE(test::error_of([&] { texture_from_photos(no_uv, s.views, o); }).find("no UVs"), std::string::npos);
  auto views = s.views;
  views[0].camera.width = 40;
  EXPECT_NE(test::error_of([&] { texture_from_photos(s.mesh, views, o); }).find("view0: photo is 32x32 but its camera is 40x32"),
            std::string::npos);
  views = s.views;
  views[1].camera.fx = std::nan("");
  EXPECT_NE(test::error_of([&] { texture_from_photos(s.mesh, views, o); }).find("view1: camera has a non-finite"),
            std::string::npos);
  views = s.views;
  views.resize(1);
  views[0].camera.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  views[0].camera.t = {0, 0, -50};  // the whole mesh behind the camera
  EXPECT_NE(test::error_of([&] { texture_from_photos(s.mesh, views, o); }).find("no face is visible"), std::string::npos);
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

std::vector<Landmark> landmarks_through(const Camera& cam, const Mesh& m, size_t n, size_t stride) {
  std::vector<Landmark> lm;
  for (size_t i = 0; lm.size() < n && i < m.positions.size(); i += stride) {
    const Vec3d p = to_double(m.positions[i]);
    const auto q = project(cam, p);
    if (q) lm.push_back({p, *q});
  }
  return lm;
}

TEST(Landmarks, PerspectiveCameraIsRecoveredFromSixOrMorePoints) {
  const Mesh m = test::icosphere(2);
  const Camera truth_cam = look_at({3, 1, 0.5}, 400);
  const std::vector<Landmark> lm = landmarks_through(truth_cam, m, 10, 13);
  ASSERT_GE(lm.size(), 6u);
  const LandmarkFit fit = fit_landmark_camera(lm, 400, 400, LandmarkModel::perspective);
  EXPECT_FALSE(fit.orthographic);
  EXPECT_LT(fit.rms_px, 1e-6);
  // Every other vertex projects where the true camera puts it.
  double worst = 0;
  for (const Vec3f& p : m.positions) {
    const auto a = project(truth_cam, to_double(p)), b = project(fit.camera, to_double(p));
    ASSERT_TRUE(a && b);
    worst = std::max(worst, std::hypot(a->x - b->x, a->y - b->y));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_NEAR(fit.camera.fx, truth_cam.fx, 1e-6 * truth_cam.fx);
  // automatic picks the (exact) perspective fit.
  EXPECT_FALSE(fit_landmark_camera(lm, 400, 400).orthographic);
}

TEST(Landmarks, OrthographicFitFromThreePointsAndExactForAnOrthographicView) {
  const Mesh m = test::icosphere(2);
  // A true scaled-orthographic view: a camera 10^6 away with f scaled to match.
  Camera ortho = look_at({1e6, 0, 0}, 300);
  ortho.fx = ortho.fy = 120.0 * 1e6;
  const std::vector<Landmark> lm = landmarks_through(ortho, m, 5, 7);
  const LandmarkFit fit = fit_landmark_camera(lm, 300, 300, LandmarkModel::orthographic);
  EXPECT_TRUE(fit.orthographic);
  EXPECT_LT(fit.rms_px, 1e-3);
  for (const Vec3f& p : m.positions) {
    const auto a = project(ortho, to_double(p)), b = project(fit.camera, to_double(p));
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(a->x, b->x, 1e-2);
    EXPECT_NEAR(a->y, b->y, 1e-2);
  }
  // Three points: the scaled orthographic camera through them.
  const std::vector<Landmark> three(lm.begin(), lm.begin() + 3);
  const LandmarkFit f3 = fit_landmark_camera(three, 300, 300);
  EXPECT_TRUE(f3.orthographic);
  EXPECT_LT(f3.rms_px, 1e-3);  // 6 equations, 6 unknowns: exact
}

TEST(Landmarks, BadInputIsRejected) {
  const std::vector<Landmark> two{{{0, 0, 0}, {1, 1}}, {{1, 0, 0}, {2, 1}}};
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(two, 10, 10); }).find("at least 3"), std::string::npos);
  const std::vector<Landmark> line{{{0, 0, 0}, {1, 1}}, {{1, 0, 0}, {2, 1}}, {{2, 0, 0}, {3, 1}}};
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(line, 10, 10); }).find("degenerate"), std::string::npos);
  std::vector<Landmark> nan = line;
  nan[1].pixel.x = std::nan("");
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(nan, 10, 10); }).find("not finite"), std::string::npos);
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(line, 10, 10, LandmarkModel::perspective); }).find("at least 6"),
            std::string::npos);
}

// Landmarks on the unit sphere (so the normal is the point) seen by `cam`: three spread over the
// visible cap (eyes and nose of a face, say).
std::vector<Landmark> sphere_landmarks(const Camera& cam, const std::vector<Vec3d>& points) {
  std::vector<Landmark> lm;
  for (const Vec3d& p : points) {
    const double l = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    const Vec3d q{p.x / l, p.y / l, p.z / l};
    lm.push_back({q, *project(cam, q), q});
  }
  return lm;
}

TEST(Landmarks, MirroredCorrespondencesAndImplausibleInputAreRejected) {
  const Camera cam = look_at({4, 0.5, 0.3}, 300);
  // Three points: "left eye", "right eye", "nose" on the side facing the camera.
  std::vector<Landmark> lm = sphere_landmarks(cam, {{1, 0.35, 0.3}, {1, -0.35, 0.3}, {1, 0, -0.1}});
  const LandmarkFit ok = fit_landmark_camera(lm, 300, 300);
  EXPECT_GT(ok.facing, 0.5);
  EXPECT_EQ(ok.loo_rms_px, -1);  // exact with 3: no leave-one-out
  ASSERT_EQ(ok.residual_px.size(), 3u);
  // Without normals the mirrored fit cannot be told apart; with them it is an error.
  std::vector<Landmark> swapped = lm;
  std::swap(swapped[0].pixel, swapped[1].pixel);
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(swapped, 300, 300); }).find("mirrored"), std::string::npos);
  std::vector<Landmark> blind = swapped;
  for (Landmark& l : blind) l.normal = {0, 0, 0};
  EXPECT_EQ(test::error_of([&] { fit_landmark_camera(blind, 300, 300); }), "no error");
  // A pixel outside the photo, a point or pixel given twice.
  std::vector<Landmark> far = lm;
  far[2].pixel.x = 9000;
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(far, 300, 300); }).find("landmarks[2]: pixel (9000, "), std::string::npos);
  std::vector<Landmark> twice = lm;
  twice.push_back(lm[1]);
  twice.back().pixel.x += 3;
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(twice, 300, 300); }).find("landmarks[1] and [3] are on the same 3D point"),
            std::string::npos);
  twice.back() = {Vec3d{0.9, 0.1, 0.42}, lm[0].pixel, {0.9, 0.1, 0.42}};
  EXPECT_NE(test::error_of([&] { fit_landmark_camera(twice, 300, 300); }).find("landmarks[0] and [3] are on the same pixel"),
            std::string::npos);
}

TEST(Landmarks, LeaveOneOutMeasuresTheErrorThatAnExactFitHides) {
  const Camera cam = look_at({4, 0.5, 0.3}, 300);
  std::vector<Landmark> lm = sphere_landmarks(cam, {{1, 0.35, 0.3}, {1, -0.35, 0.3}, {1, 0, -0.1}, {1, 0.2, -0.4}, {1, -0.3, -0.3}});
  // 2 px of click noise on every landmark.
  const double noise[5][2] = {{2, -1}, {-2, 1}, {1, 2}, {-1, -2}, {2, 2}};
  for (size_t i = 0; i < lm.size(); ++i) lm[i].pixel.x += noise[i][0], lm[i].pixel.y += noise[i][1];
  const LandmarkFit f = fit_landmark_camera(lm, 300, 300, LandmarkModel::orthographic);
  EXPECT_GT(f.rms_px, 0.3);              // over-determined: the noise shows
  EXPECT_GT(f.loo_rms_px, f.rms_px);     // and predicting held-out points is harder still
  EXPECT_LT(f.loo_rms_px, 30.0);
}

TEST(Landmarks, SinglePhotoTexturesTheFrontOfTheSphere) {
  Scene s(1, 200);
  const std::vector<Landmark> lm = landmarks_through(s.views[0].camera, s.mesh, 12, 17);
  PhotoView v = s.views[0];
  v.camera = fit_landmark_camera(lm, 200, 200).camera;
  PhotoTextureOptions o;
  o.resolution = 256;
  PhotoTextureReport r;
  const Image tex = texture_from_photos(s.mesh, {v}, o, &r);
  // From 4 radii away a photo sees a cap of 75 degrees (37% of the sphere), less its grazing rim.
  EXPECT_GT(r.faces_unseen, r.faces / 2);
  EXPECT_LT(r.faces_unseen, r.faces * 4 / 5);
  EXPECT_EQ(r.faces_per_view[0] + r.faces_unseen, r.faces);
}

}  // namespace
}  // namespace texforge

#include "io/landmarks.hpp"

namespace texforge {
namespace {

TEST(Landmarks, FileFormat) {
  const auto l = io::parse_landmarks(R"({"landmarks": [{"vertex": 3, "pixel": [10, 20]},
      {"point": [1, 2, 3], "pixel": [0, 0]}], "pixel_centers": "integer"})", "lm.json");
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].vertex, 3);
  EXPECT_DOUBLE_EQ(l[0].pixel.x, 10.5);  // integer centres -> texforge's half-pixel convention
  EXPECT_EQ(l[1].vertex, -1);
  EXPECT_DOUBLE_EQ(l[1].point.z, 3.0);
  auto err = [](const char* text) { return test::error_of([&] { io::parse_landmarks(text, "lm.json"); }); };
  EXPECT_NE(err("{").find("lm.json: not valid JSON"), std::string::npos);
  EXPECT_NE(err(R"({"landmarks": [{"pixel": [1]}]})").find("landmarks[0]: needs \"pixel\""), std::string::npos);
  EXPECT_NE(err(R"({"landmarks": [{"pixel": [1, 2]}]})").find("needs \"vertex\""), std::string::npos);
  EXPECT_NE(err(R"({"landmarks": [{"vertex": -2, "pixel": [1, 2]}]})").find("non-negative"), std::string::npos);
  EXPECT_NE(err(R"({"landmarks": [{"point": [1, "a", 2], "pixel": [1, 2]}]})").find("must be numbers"), std::string::npos);
  EXPECT_NE(err(R"({"landmarks": [], "pixel_centers": "odd"})").find("pixel_centers"), std::string::npos);
  EXPECT_NE(err(R"({"landmarks": [{"vertex": 1, "pixel": [1e999, 2]}]})").find("lm.json"), std::string::npos);
}

}  // namespace
}  // namespace texforge
