// weather/ synthesis: degree guidance (the texel's colour follows its degree), independence from
// the atlas (the same surface point gets the same value whatever its uv: seamless charts), normal
// maps (a flat sample stays flat; a sloped one keeps its slope), bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/image.hpp"
#include "core/tangents.hpp"
#include "test_util.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

// The square [-1,1]^2 at z = 0 (normal +z) as n x n quads; uv = transform of ((x+1)/2, (y+1)/2).
Mesh plane(int n, bool rotated_uv = false) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.positions.push_back({-1.f + 2.f * float(i) / float(n), -1.f + 2.f * float(j) / float(n), 0});
  auto id = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  for (const Vec3f& p : m.positions) {
    const float u = (p.x + 1) / 2, v = (p.y + 1) / 2;
    // rotated: the atlas turned a quarter, another layout of the same surface
    m.uv.values.push_back(rotated_uv ? Vec2f{v, 1 - u} : Vec2f{u, v});
  }
  m.uv.index = m.triangles;
  compute_normals(m);
  compute_tangents(m);
  return m;
}

// A sample: left half red (degree 0), right half blue (degree 1), flat normal map unless `slope`.
WeatherSample two_tone_sample(int size, float slope = 0) {
  WeatherSample s;
  s.albedo = make_image(size, size, 3, PixelType::u8, ColorSpace::srgb);
  s.normal = make_image(size, size, 3, PixelType::u8, ColorSpace::linear);
  s.degree = make_image(size, size, 1, PixelType::f32, ColorSpace::linear);
  const float z = 1 / std::sqrt(1 + slope * slope);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const bool right = x >= size / 2;
      uint8_t* a = s.albedo.row<uint8_t>(y) + x * 3;
      a[0] = right ? 20 : 220, a[1] = 30, a[2] = right ? 220 : 20;
      uint8_t* n = s.normal.row<uint8_t>(y) + x * 3;
      n[0] = uint8_t(std::lround((slope * z * 0.5f + 0.5f) * 255)), n[1] = 128, n[2] = uint8_t(std::lround((z * 0.5f + 0.5f) * 255));
      s.degree.row<float>(y)[x] = right ? 1.f : 0.f;
    }
  return s;
}

std::vector<float> degrees_along_x(const Mesh& m) {
  std::vector<float> d;
  for (const Vec3f& p : m.positions) d.push_back((p.x + 1) / 2);
  return d;
}

TEST(WeatherSynthesis, ColourFollowsTheDegree) {
  const Mesh m = plane(8);
  SynthesisOptions o;
  o.texture_size = 64;
  WeatherSample s = two_tone_sample(96);
  s.texel_size = 2.0 / 96;  // the sample spans the plane once
  const SynthesisResult r = synthesize_weathered(m, degrees_along_x(m), s, o);
  ASSERT_EQ(r.base_color.width, 64);
  EXPECT_NEAR(r.degree_min, 0, 0.02);
  EXPECT_NEAR(r.degree_max, 1, 0.02);
  EXPECT_EQ(r.texels, 64u * 64u);
  // Blue share per texel column (u = degree): low on the clean side, high on the weathered side,
  // rising with the degree.
  std::vector<double> blue_share(64, 0);
  for (int x = 0; x < 64; ++x) {
    double b = 0, rr = 0;
    for (int y = 0; y < 64; ++y) {
      const uint8_t* c = r.base_color.row<uint8_t>(y) + x * 3;
      rr += c[0], b += c[2];
    }
    blue_share[size_t(x)] = b / (b + rr);
  }
  double left = 0, right = 0;
  for (int x = 0; x < 10; ++x) left += blue_share[size_t(x)] / 10, right += blue_share[size_t(63 - x)] / 10;
  EXPECT_LT(left, 0.3);
  EXPECT_GT(right, 0.7);
  // Pearson correlation of the column's blue share with its degree.
  double my = 0, sxy = 0, sxx = 0, syy = 0;
  for (int x = 0; x < 64; ++x) my += blue_share[size_t(x)] / 64.0;
  for (int x = 0; x < 64; ++x) {
    const double ex = double(x) - 31.5, dy = blue_share[size_t(x)] - my;
    sxy += ex * dy, sxx += ex * ex, syy += dy * dy;
  }
  EXPECT_GT(sxy / std::sqrt(sxx * syy), 0.85);
  // A flat sample gives flat normals (code 128 decodes to +0.004, a 0.2-degree tilt in random
  // directions, which the variance-preserving blends keep: +-2 codes).
  for (size_t i = 0; i < r.normal.data.size(); i += 3) {
    ASSERT_NEAR(r.normal.data[i], 128, 2);
    ASSERT_NEAR(r.normal.data[i + 1], 128, 2);
    ASSERT_GE(r.normal.data[i + 2], 254);
  }
}

TEST(WeatherSynthesis, TheSameSurfacePointGetsTheSameTexelWhateverTheAtlas) {
  const Mesh a = plane(6), b = plane(6, true);
  SynthesisOptions o;
  o.texture_size = 128;
  o.padding = 2;
  WeatherSample s = two_tone_sample(64, 0.5f);
  s.texel_size = 2.0 / 64;
  const SynthesisResult ra = synthesize_weathered(a, degrees_along_x(a), s, o);
  const SynthesisResult rb = synthesize_weathered(b, degrees_along_x(b), s, o);
  // Texel (x, y) of layout a is the surface point that texel (W-1-y, x) of layout b shows.
  const int W = 128;
  int compared = 0, same = 0;
  for (int y = 0; y < W; ++y)
    for (int x = 0; x < W; ++x) {
      const uint8_t* ca = ra.base_color.row<uint8_t>(y) + x * 3;
      const uint8_t* cb = rb.base_color.row<uint8_t>(x) + (W - 1 - y) * 3;
      const uint8_t* na = ra.normal.row<uint8_t>(y) + x * 3;
      const uint8_t* nb = rb.normal.row<uint8_t>(x) + (W - 1 - y) * 3;
      ++compared;
      bool ok = true;
      for (int c = 0; c < 3; ++c) ok &= std::abs(int(ca[c]) - int(cb[c])) <= 2;
      // The tangent frame turns with the atlas, so the normal map's x and y differ between the
      // layouts; its z (the world normal's component along the surface normal) must not.
      ok &= std::abs(int(na[2]) - int(nb[2])) <= 2;
      same += ok;
    }
  EXPECT_GE(same, compared * 99 / 100) << same << " of " << compared;
}

TEST(WeatherSynthesis, SlopedSampleKeepsItsSlopeUnderRandomPatchRotations) {
  const Mesh m = plane(4);
  SynthesisOptions o;
  o.texture_size = 48;
  WeatherSample s = two_tone_sample(64, 0.5f);  // every sample normal tilted atan(0.5) = 26.6 deg
  s.texel_size = 2.0 / 64;
  const SynthesisResult r = synthesize_weathered(m, degrees_along_x(m), s, o);
  double tilt = 0, n = 0;
  bool varied = false;
  for (size_t i = 0; i < r.normal.data.size(); i += 3) {
    const double x = r.normal.data[i] / 127.5 - 1, y = r.normal.data[i + 1] / 127.5 - 1, z = r.normal.data[i + 2] / 127.5 - 1;
    tilt += std::atan2(std::hypot(x, y), z) * 180 / M_PI, n += 1;
    varied |= std::abs(y) > 0.2;  // rotated patches turn the slope
  }
  EXPECT_NEAR(tilt / n, 26.6, 4.0);
  EXPECT_TRUE(varied);
}

TEST(WeatherSynthesis, BadInputsAreOneLineErrors) {
  const Mesh m = plane(2);
  const WeatherSample s = two_tone_sample(32);
  std::vector<float> d = degrees_along_x(m);
  EXPECT_NE(test::error_of([&] { synthesize_weathered(Mesh{}, {}, s); }).find("no faces"), std::string::npos);
  Mesh no_uv = m;
  no_uv.uv = {};
  EXPECT_NE(test::error_of([&] { synthesize_weathered(no_uv, d, s); }).find("no UV atlas"), std::string::npos);
  EXPECT_NE(test::error_of([&] { synthesize_weathered(m, {0.5f}, s); }).find("1 degrees for 9 vertices"), std::string::npos);
  d[4] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(test::error_of([&] { synthesize_weathered(m, d, s); }).find("vertex 4 has degree nan"), std::string::npos);
  d[4] = 1.5f;
  EXPECT_NE(test::error_of([&] { synthesize_weathered(m, d, s); }).find("outside [0, 1]"), std::string::npos);
  d[4] = 0.5f;
  WeatherSample bad = s;
  bad.degree = make_image(16, 16, 1, PixelType::f32, ColorSpace::linear);
  EXPECT_NE(test::error_of([&] { synthesize_weathered(m, d, bad); }).find("all maps must have one size"), std::string::npos);
  bad = s;
  bad.degree.row<float>(3)[5] = 2.f;
  EXPECT_NE(test::error_of([&] { synthesize_weathered(m, d, bad); }).find("pixel (5, 3) is outside [0, 1]"), std::string::npos);
  SynthesisOptions o;
  o.texture_size = 8;
  EXPECT_NE(test::error_of([&] { synthesize_weathered(m, d, s, o); }).find("texture size 8"), std::string::npos);
}

}  // namespace
}  // namespace texforge
