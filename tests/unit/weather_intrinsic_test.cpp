// weather/intrinsic: decompose_intrinsic on synthetic albedo x shading (<= 96 x 96): albedo and
// shading up to scale better than the trivial baselines (the photo as albedo; a constant albedo),
// the photo reproduced, sRGB and grey input, strokes, a coloured cast shadow, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <utility>
#include <vector>

#include "core/image.hpp"
#include "test_util.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

constexpr int kSize = 96;

struct Scene {
  std::vector<float> albedo;   // RGB
  std::vector<float> shading;  // grey
  Image photo;                 // f32 linear RGB = albedo x shading
};

using AlbedoFn = std::function<std::array<float, 3>(int, int)>;
using ShadingFn = std::function<float(int, int)>;

Scene make_scene(const AlbedoFn& albedo, const ShadingFn& shading, int n = kSize) {
  Scene s;
  s.photo = make_image(n, n, 3, PixelType::f32, ColorSpace::linear);
  float* p = reinterpret_cast<float*>(s.photo.data.data());
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const auto a = albedo(x, y);
      const float sh = shading(x, y);
      for (int k = 0; k < 3; ++k) {
        s.albedo.push_back(a[k]);
        p[(size_t(y) * n + x) * 3 + k] = a[k] * sh;
      }
      s.shading.push_back(sh);
    }
  return s;
}

// Smooth bumpy shading in [0.25, 1].
float bumps(int x, int y) {
  return 0.625f + 0.375f * std::sin(x * 0.21f + 0.5f) * std::cos(y * 0.17f - 0.3f);
}

// Discs of rust on grey metal, and a green stripe.
std::array<float, 3> patches(int x, int y) {
  const auto disc = [&](float cx, float cy, float r) { return (x - cx) * (x - cx) + (y - cy) * (y - cy) < r * r; };
  if (disc(30, 30, 14) || disc(70, 60, 18)) return {0.55f, 0.22f, 0.07f};
  if (x > 10 && x < 22) return {0.12f, 0.40f, 0.20f};
  return {0.40f, 0.42f, 0.45f};
}

// Scale-invariant relative squared error: min_a |truth - a est|^2 / |truth|^2.
double si_error(const std::vector<float>& truth, const std::vector<float>& est) {
  double te = 0, ee = 0, tt = 0;
  for (size_t i = 0; i < truth.size(); ++i) te += truth[i] * est[i], ee += est[i] * est[i], tt += truth[i] * truth[i];
  const double a = ee > 0 ? te / ee : 0.0;
  return std::max(0.0, tt - 2 * a * te + a * a * ee) / tt;
}

std::vector<float> floats(const Image& im) {
  const float* f = reinterpret_cast<const float*>(im.data.data());
  return std::vector<float>(f, f + size_t(im.width) * im.height * im.channels);
}

std::vector<float> intensity(const Image& photo) {
  const std::vector<float> f = floats(photo);
  std::vector<float> out;
  for (size_t i = 0; i < f.size(); i += 3) out.push_back((f[i] + f[i + 1] + f[i + 2]) / 3);
  return out;
}

struct Errors {
  double albedo = 0, shading = 0;
};

Errors errors_of(const Scene& s, const IntrinsicResult& r) {
  return {si_error(s.albedo, floats(r.albedo)), si_error(s.shading, floats(r.shading))};
}

// The better of the two trivial baselines on albedo and on shading.
Errors baseline(const Scene& s) {
  const std::vector<float> ones_rgb(s.albedo.size(), 1.f), ones(s.shading.size(), 1.f);
  return {std::min(si_error(s.albedo, floats(s.photo)), si_error(s.albedo, ones_rgb)),
          std::min(si_error(s.shading, ones), si_error(s.shading, intensity(s.photo)))};
}

TEST(WeatherIntrinsic, AppgenBeatsTrivialBaselines) {
  const Scene s = make_scene(patches, bumps);
  const IntrinsicResult r = decompose_intrinsic(s.photo);
  ASSERT_EQ(r.albedo.width, kSize);
  ASSERT_EQ(r.albedo.channels, 3);
  ASSERT_EQ(r.albedo.type, PixelType::f32);
  ASSERT_EQ(r.shading.channels, 1);
  ASSERT_EQ(r.shading.type, PixelType::f32);
  const Errors e = errors_of(s, r), b = baseline(s);
  EXPECT_LT(e.albedo, 0.2 * b.albedo) << e.albedo << " vs " << b.albedo;
  EXPECT_LT(e.shading, 0.2 * b.shading) << e.shading << " vs " << b.shading;
  EXPECT_LT(e.albedo, 0.01);
  EXPECT_LT(e.shading, 0.01);
}

TEST(WeatherIntrinsic, RetinexBeatsTrivialBaselines) {
  const Scene s = make_scene(patches, bumps);
  IntrinsicOptions o;
  o.method = IntrinsicMethod::retinex;
  const Errors e = errors_of(s, decompose_intrinsic(s.photo, o)), b = baseline(s);
  EXPECT_LT(e.albedo, 0.5 * b.albedo) << e.albedo << " vs " << b.albedo;
  EXPECT_LT(e.shading, 0.5 * b.shading) << e.shading << " vs " << b.shading;
}

TEST(WeatherIntrinsic, ReproducesThePhotoAndFixesTheScale) {
  const Scene s = make_scene(patches, bumps);
  for (IntrinsicMethod m : {IntrinsicMethod::appgen, IntrinsicMethod::retinex}) {
    IntrinsicOptions o;
    o.method = m;
    o.clean_highlights = false;
    const IntrinsicResult r = decompose_intrinsic(s.photo, o);
    const std::vector<float> a = floats(r.albedo), sh = floats(r.shading), p = floats(s.photo);
    double worst = 0;
    for (size_t i = 0; i < sh.size(); ++i)
      for (int k = 0; k < 3; ++k) worst = std::max(worst, double(std::abs(a[i * 3 + k] * sh[i] - p[i * 3 + k])));
    EXPECT_LT(worst, 1e-4) << intrinsic_method_name(m);
    // the shading's 95th percentile is 1 (or the albedo's top at most 1)
    std::vector<float> sorted = sh;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_LE(sorted[size_t(0.95 * (sorted.size() - 1))], 1.0001f);
    EXPECT_LE(*std::max_element(a.begin(), a.end()), 1.05f);
  }
}

TEST(WeatherIntrinsic, SrgbAndGreyInput) {
  const Scene s = make_scene(patches, bumps);
  Image u8 = make_image(kSize, kSize, 3, PixelType::u8, ColorSpace::srgb);
  const std::vector<float> p = floats(s.photo);
  for (size_t i = 0; i < p.size(); ++i) u8.data[i] = uint8_t(std::lround(255.f * linear_to_srgb(p[i])));
  const Errors e = errors_of(s, decompose_intrinsic(u8)), b = baseline(s);
  EXPECT_LT(e.albedo, 0.3 * b.albedo) << "sRGB u8 input is linearized";
  EXPECT_LT(e.shading, 0.3 * b.shading);
  // a grey photo: one chroma, so the albedo is flat and the shading carries the photo
  Image grey = make_image(kSize, kSize, 1, PixelType::u16, ColorSpace::linear);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) grey.row<uint16_t>(y)[x] = uint16_t(std::lround(65535.f * 0.5f * bumps(x, y)));
  const IntrinsicResult g = decompose_intrinsic(grey);
  std::vector<float> truth;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) truth.push_back(bumps(x, y));
  EXPECT_LT(si_error(truth, floats(g.shading)), 1e-4);
}

// Two greys of the same chroma: AppGen's local-albedo assumption gives them one albedo, and the
// square's edge lands in the shading; a stroke on the square makes it a material of its own.
TEST(WeatherIntrinsic, StrokesSeparateMaterialsOfOneChroma) {
  const auto in_square = [](int x, int y) { return x >= 28 && x < 68 && y >= 28 && y < 68; };
  const Scene s = make_scene(
      [&](int x, int y) {
        const float v = in_square(x, y) ? 0.25f : 0.7f;
        return std::array<float, 3>{v, v * 0.9f, v * 0.8f};
      },
      bumps);
  const Errors plain = errors_of(s, decompose_intrinsic(s.photo));
  Image strokes = make_image(kSize, kSize, 1, PixelType::u8, ColorSpace::linear);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) strokes.row<uint8_t>(y)[x] = in_square(x, y) ? 255 : 0;
  IntrinsicOptions o;
  o.strokes = &strokes;
  const Errors stroked = errors_of(s, decompose_intrinsic(s.photo, o));
  EXPECT_GT(plain.albedo, 0.05) << "without strokes the square is not in the albedo";
  EXPECT_LT(stroked.albedo, 0.2 * plain.albedo) << stroked.albedo << " vs " << plain.albedo;
  EXPECT_LT(stroked.shading, 0.2 * plain.shading) << stroked.shading << " vs " << plain.shading;
}

// A cast shadow lit only by a bluish sky (the sun is warm white): its chroma differs from the lit
// part of the same materials, yet it belongs to the shading.
TEST(WeatherIntrinsic, ColouredCastShadowGoesToShading) {
  const auto in_shadow = [](int x, int y) { return x > 50 && x < 68 && y > 20 && y < 75; };
  const std::array<float, 3> sun{0.9f, 0.85f, 0.76f}, sky{0.04f, 0.056f, 0.096f};
  Image photo = make_image(kSize, kSize, 3, PixelType::f32, ColorSpace::linear);
  std::vector<float> albedo;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const auto a = patches(x, y);
      const float lit = in_shadow(x, y) ? 0.f : 0.8f + 0.2f * std::sin(x * 0.2f);
      for (int k = 0; k < 3; ++k) {
        photo.row<float>(y)[x * 3 + k] = a[k] * (lit * sun[k] + sky[k]);
        albedo.push_back(a[k]);
      }
    }
  const IntrinsicResult r = decompose_intrinsic(photo);
  const std::vector<float> sh = floats(r.shading), a = floats(r.albedo);
  double in = 0, out = 0, ai = 0, ao = 0;
  int ni = 0, no = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 40; x < 68; ++x) {  // the metal on both sides of the shadow's left edge
      const size_t i = size_t(y) * kSize + x;
      if (patches(x, y)[0] != 0.40f || (x > 45 && x < 56)) continue;
      const double aa = (a[i * 3] + a[i * 3 + 1] + a[i * 3 + 2]) / 3;
      if (in_shadow(x, y)) in += sh[i], ai += aa, ++ni;
      else if (y > 20 && y < 75) out += sh[i], ao += aa, ++no;
    }
  ASSERT_GT(ni, 100);
  ASSERT_GT(no, 100);
  EXPECT_LT(in / ni, 0.3 * (out / no)) << "the shadow is dark in the shading";
  EXPECT_NEAR((ai / ni) / (ao / no), 1.0, 0.25) << "and gone from the albedo";
  EXPECT_LT(si_error(albedo, a), 0.5 * si_error(albedo, floats(photo)));
}

TEST(WeatherIntrinsic, TinyAndThinPhotosGiveFiniteResults) {
  Image one = make_image(1, 1, 3, PixelType::u8, ColorSpace::srgb);
  one.data = {200, 100, 50};
  EXPECT_NE(test::error_of([&] { decompose_intrinsic(one); }).find("constant"), std::string::npos);
  for (const auto& [w, h] : {std::pair{2, 1}, std::pair{1, 7}, std::pair{7, 1}, std::pair{3, 2}, std::pair{5, 40}}) {
    Image photo = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
    for (size_t i = 0; i < photo.data.size(); ++i) photo.data[i] = uint8_t(40 + (i * 37) % 180);
    for (IntrinsicMethod m : {IntrinsicMethod::appgen, IntrinsicMethod::retinex}) {
      IntrinsicOptions o;
      o.method = m;
      const IntrinsicResult r = decompose_intrinsic(photo, o);
      ASSERT_EQ(r.albedo.width, w);
      ASSERT_EQ(r.shading.height, h);
      for (float v : floats(r.albedo)) ASSERT_TRUE(std::isfinite(v) && v >= 0) << w << "x" << h;
      for (float v : floats(r.shading)) ASSERT_TRUE(std::isfinite(v) && v >= 0) << w << "x" << h;
    }
  }
}

TEST(WeatherIntrinsic, BadInputThrowsOneLine) {
  using test::error_of;
  IntrinsicOptions o;
  EXPECT_NE(error_of([&] { decompose_intrinsic(Image{}); }).find("empty photo"), std::string::npos);
  Image grey = make_image(16, 16, 3, PixelType::u8, ColorSpace::srgb);
  std::fill(grey.data.begin(), grey.data.end(), uint8_t(128));
  EXPECT_NE(error_of([&] { decompose_intrinsic(grey); }).find("constant"), std::string::npos);
  Image orange = make_image(16, 16, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < orange.data.size(); ++i) orange.data[i] = uint8_t(i % 3 == 0 ? 220 : i % 3 == 1 ? 120 : 30);
  EXPECT_NE(error_of([&] { decompose_intrinsic(orange); }).find("constant"), std::string::npos);
  Image black = make_image(16, 16, 3, PixelType::u8, ColorSpace::srgb);
  EXPECT_NE(error_of([&] { decompose_intrinsic(black); }).find("black"), std::string::npos);
  const Scene s = make_scene(patches, bumps, 32);
  Image strokes = make_image(16, 32, 1, PixelType::u8, ColorSpace::linear);
  o.strokes = &strokes;
  const std::string wrong_size = error_of([&] { decompose_intrinsic(s.photo, o); });
  EXPECT_NE(wrong_size.find("stroke mask is 16x32, the photo 32x32"), std::string::npos) << wrong_size;
  Image rgb_strokes = make_image(32, 32, 3, PixelType::u8, ColorSpace::linear);
  o.strokes = &rgb_strokes;
  EXPECT_NE(error_of([&] { decompose_intrinsic(s.photo, o); }).find("1-channel u8"), std::string::npos);
  o.strokes = nullptr;
  o.window = 1;
  EXPECT_NE(error_of([&] { decompose_intrinsic(s.photo, o); }).find("window"), std::string::npos);
  o.window = 20;
  Image nan_photo = s.photo;
  reinterpret_cast<float*>(nan_photo.data.data())[5] = NAN;
  EXPECT_NE(error_of([&] { decompose_intrinsic(nan_photo); }).find("non-finite"), std::string::npos);
  for (const std::string& m : {error_of([&] { decompose_intrinsic(grey); }), wrong_size}) {
    EXPECT_EQ(m.find('\n'), std::string::npos);
    EXPECT_EQ(m.rfind("decompose_intrinsic: ", 0), 0u) << m;
  }
}

}  // namespace
}  // namespace texforge
