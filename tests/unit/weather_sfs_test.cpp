// weather/ shape from shading: light estimate on analytic scenes (with cast shadows: direction;
// gentle bumps: tilt axis and slant), multiscale against
// Tsai-Shah (mean angular error of the normal map against the exact normals), the normal map's
// glTF convention and the height's sign, bad inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "core/image.hpp"
#include "core/math.hpp"
#include "test_util.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

Vec3f light_from(double tilt_deg, double slant_deg) {
  const double t = tilt_deg * std::numbers::pi / 180, s = slant_deg * std::numbers::pi / 180;
  return {float(std::cos(t) * std::sin(s)), float(std::sin(t) * std::sin(s)), float(std::cos(s))};
}

double angle_deg(Vec3f a, Vec3f b) {
  return std::acos(std::clamp(double(dot(normalized(a), normalized(b))), -1.0, 1.0)) * 180 / std::numbers::pi;
}

// A height field h(column, row) with its exact slopes, rendered Lambertian (albedo 0.8).
struct Scene {
  int n = 0;
  std::vector<Vec3f> normal;  // image space: x right, y up, z out
  Image shading;
};
using Field = std::function<void(double c, double r, double& h, double& gc, double& gr)>;

// cast_shadows: marched towards the light over the height; ambient added everywhere.
Scene render(int n, const Field& f, Vec3f light, bool cast_shadows = false, float ambient = 0.f) {
  Scene s;
  s.n = n;
  s.shading = make_image(n, n, 1, PixelType::f32, ColorSpace::linear);
  std::vector<double> hh;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      double h, gc, gr;
      f(c, r, h, gc, gr);
      const Vec3f nn = normalized(Vec3f{float(-gc), float(gr), 1.f});  // rows run down, y up
      s.normal.push_back(nn);
      hh.push_back(h);
    }
  const double sxy = std::hypot(light.x, light.y);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      float e = 0.8f * std::max(0.f, dot(s.normal[size_t(r) * n + c], light));
      if (cast_shadows && e > 0 && sxy > 0) {
        double cc = c, rr = r, z = hh[size_t(r) * n + c];
        for (int k = 0; k < 2 * n; ++k) {
          cc += light.x / sxy, rr -= light.y / sxy, z += light.z / sxy;
          const int ic = int(std::lround(cc)), ir = int(std::lround(rr));
          if (ic < 0 || ir < 0 || ic >= n || ir >= n) break;
          if (hh[size_t(ir) * n + ic] > z + 0.5) { e = 0; break; }
        }
      }
      s.shading.row<float>(r)[c] = e + ambient;
    }
  return s;
}

struct Bump { double c, r, radius, height; };
Field bumps(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Bump> b;
  for (int i = 0; i < n * n / 400; ++i) {
    const double rad = 3 + 8 * U(rng);
    b.push_back({U(rng) * n, U(rng) * n, rad, rad * (0.3 + 0.5 * U(rng))});
  }
  return [b](double c, double r, double& h, double& gc, double& gr) {
    h = gc = gr = 0;
    for (const Bump& k : b) {
      const double dc = c - k.c, dr = r - k.r, s2 = k.radius * k.radius, e = k.height * std::exp(-(dc * dc + dr * dr) / (2 * s2));
      h += e, gc -= dc / s2 * e, gr -= dr / s2 * e;
    }
  };
}
// Half-buried spheres with steep rims (attached + cast shadows, like the Blender scenes).
Field spheres(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Bump> b;
  for (int i = 0; i < n * n / 900; ++i) b.push_back({U(rng) * n, U(rng) * n, 4 + 6 * U(rng), 0});
  return [b](double c, double r, double& h, double& gc, double& gr) {
    h = gc = gr = 0;
    for (const Bump& k : b) {
      const double dc = c - k.c, dr = r - k.r, R2 = k.radius * k.radius, z2 = R2 - dc * dc - dr * dr;
      if (z2 <= 0.09 * R2) continue;
      const double z = std::sqrt(z2);
      if (z - 0.3 * k.radius > h) h = z - 0.3 * k.radius, gc = -dc / z, gr = -dr / z;
    }
  };
}
Field waves(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  struct W { double kc, kr, ph, amp; };
  std::vector<W> w;
  for (int oct = 0; oct < 4; ++oct)
    for (int k = 0; k < 8; ++k) {
      const double th = U(rng) * 2 * std::numbers::pi, k0 = 2 * std::numbers::pi / (32.0 / (1 << oct) * (0.8 + 0.4 * U(rng)));
      w.push_back({k0 * std::cos(th), k0 * std::sin(th), U(rng) * 6.283, 0.12 / k0});
    }
  return [w](double c, double r, double& h, double& gc, double& gr) {
    h = gc = gr = 0;
    for (const W& x : w) {
      const double a = x.kc * c + x.kr * r + x.ph;
      h += x.amp * std::sin(a), gc += x.amp * x.kc * std::cos(a), gr += x.amp * x.kr * std::cos(a);
    }
  };
}

Vec3f decode(const Image& normal, int c, int r) {
  const uint8_t* p = normal.row<uint8_t>(r) + 3 * c;
  return {p[0] / 127.5f - 1.f, p[1] / 127.5f - 1.f, p[2] / 127.5f - 1.f};
}
double mean_error(const Scene& s, const Image& normal) {
  double sum = 0;
  for (int r = 0; r < s.n; ++r)
    for (int c = 0; c < s.n; ++c) sum += angle_deg(decode(normal, c, r), s.normal[size_t(r) * s.n + c]);
  return sum / (double(s.n) * s.n);
}
double flat_error(const Scene& s) {
  double sum = 0;
  for (const Vec3f& n : s.normal) sum += angle_deg(n, {0, 0, 1});
  return sum / double(s.normal.size());
}

SfsResult solve(const Scene& s, SfsMethod m, std::optional<Vec3f> light) {
  SfsOptions o;
  o.method = m;
  o.light = light;
  return shape_from_shading(s.shading, o);
}

// Steep caps cast shadows: tilt with its sign (from the shadows' sharp far edges) and slant.
TEST(WeatherSfs, LightEstimateWithCastShadows) {
  for (const double tilt : {30.0, 150.0, -100.0, 250.0}) {
    const Vec3f L = light_from(tilt, 50);
    const Scene s = render(96, spheres(96, 7), L, true, 0.05f);
    const Vec3f est = estimate_light_direction(s.shading);
    EXPECT_NEAR(length(est), 1.f, 1e-4f);
    EXPECT_LT(angle_deg(est, L), 15.0) << "tilt " << tilt << ": estimate (" << est.x << ", " << est.y << ", " << est.z << ")";
  }
}

// Gentle bumps without cast shadows: the tilt's axis and the slant (the sign is a prior there).
TEST(WeatherSfs, LightAxisOnGentleBumps) {
  for (const double tilt : {30.0, 150.0, -100.0}) {
    const Vec3f L = light_from(tilt, 45);
    const Scene s = render(96, bumps(96, 7), L);
    const Vec3f est = estimate_light_direction(s.shading);
    const double axis = std::abs(double(est.x) * L.x + double(est.y) * L.y) /
                        (std::hypot(est.x, est.y) * std::hypot(L.x, L.y));
    EXPECT_GT(axis, std::cos(15 * std::numbers::pi / 180)) << "tilt " << tilt;
    EXPECT_NEAR(std::acos(est.z) * 180 / std::numbers::pi, 45.0, 10.0) << "tilt " << tilt;
  }
}

TEST(WeatherSfs, MultiscaleBeatsTsaiShah) {
  struct Case { const char* name; Field f; Vec3f L; };
  const Case cases[] = {{"bumps", bumps(96, 3), light_from(40, 45)}, {"waves", waves(5), light_from(-120, 50)}};
  for (const Case& k : cases) {
    const Scene s = render(96, k.f, k.L);
    const double ts = mean_error(s, solve(s, SfsMethod::tsai_shah, k.L).normal);
    const double ms = mean_error(s, solve(s, SfsMethod::multiscale, k.L).normal);
    const double flat = flat_error(s);
    EXPECT_LT(ms, 0.7 * ts) << k.name << ": multiscale " << ms << " deg, tsai-shah " << ts << " deg";
    EXPECT_LT(ms, 0.7 * flat) << k.name << ": multiscale " << ms << " deg, flat " << flat << " deg";
  }
}

TEST(WeatherSfs, HeightAndResultShape) {
  const Vec3f L = light_from(60, 40);
  const Scene s = render(64, bumps(64, 11), L);
  for (const SfsMethod m : {SfsMethod::tsai_shah, SfsMethod::multiscale}) {
    const SfsResult r = solve(s, m, Vec3f{L.x * 3, L.y * 3, L.z * 3});  // not unit: normalized
    EXPECT_NEAR(angle_deg(r.light, L), 0.0, 1e-3);
    EXPECT_NEAR(length(r.light), 1.f, 1e-5f);
    ASSERT_EQ(r.height.width, 64);
    ASSERT_EQ(r.height.height, 64);
    ASSERT_EQ(r.height.channels, 1);
    ASSERT_EQ(r.height.type, PixelType::f32);
    ASSERT_EQ(r.normal.channels, 3);
    ASSERT_EQ(r.normal.type, PixelType::u8);
    double sum = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) sum += r.height.row<float>(y)[x];
    EXPECT_NEAR(sum / (64 * 64), 0.0, 1e-3);
  }
}

// One bump in the middle: its height is positive at the top, its right flank faces +x (the
// height falls to the right there; where it rises to the right, on the left flank, the normal
// faces -x), its upper flank (towards row 0) faces +y; glTF RGB8 n * 0.5 + 0.5.
TEST(WeatherSfs, NormalMapConvention) {
  const int n = 64;
  const Field one = [](double c, double r, double& h, double& gc, double& gr) {
    const double dc = c - 32, dr = r - 32, s2 = 100, e = 8 * std::exp(-(dc * dc + dr * dr) / (2 * s2));
    h = e, gc = -dc / s2 * e, gr = -dr / s2 * e;
  };
  for (const double tilt : {20.0, 110.0, 200.0}) {
    const Vec3f L = light_from(tilt, 50);
    const Scene s = render(n, one, L);
    const SfsResult r = solve(s, SfsMethod::multiscale, L);
    EXPECT_GT(r.height.row<float>(32)[32], r.height.row<float>(4)[4] + 2.f) << "tilt " << tilt;
    const uint8_t* right = r.normal.row<uint8_t>(32) + 3 * 42;
    const uint8_t* left = r.normal.row<uint8_t>(32) + 3 * 22;
    const uint8_t* top = r.normal.row<uint8_t>(22) + 3 * 32;
    const uint8_t* bottom = r.normal.row<uint8_t>(42) + 3 * 32;
    EXPECT_GT(right[0], 145) << "tilt " << tilt;
    EXPECT_LT(left[0], 111) << "tilt " << tilt;
    EXPECT_GT(top[1], 145) << "tilt " << tilt;
    EXPECT_LT(bottom[1], 111) << "tilt " << tilt;
    EXPECT_NEAR(right[1], 128, 12) << "tilt " << tilt;
    EXPECT_GT(right[2], 128);
    // Flat ground far from the bump: (0, 0, 1) -> (128, 128, 255).
    const uint8_t* corner = r.normal.row<uint8_t>(3) + 3 * 3;
    EXPECT_NEAR(corner[0], 128, 6);
    EXPECT_NEAR(corner[1], 128, 6);
    EXPECT_GT(corner[2], 250);
  }
}

TEST(WeatherSfs, BadInputsThrow) {
  auto one_line = [](const std::string& m) { return m != "no error" && m.find('\n') == std::string::npos; };
  const Scene s = render(32, bumps(32, 1), light_from(0, 45));
  EXPECT_TRUE(one_line(test::error_of([&] { shape_from_shading(Image{}); })));
  EXPECT_TRUE(one_line(test::error_of([&] { estimate_light_direction(Image{}); })));
  Image grey = make_image(32, 32, 1, PixelType::f32, ColorSpace::linear);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) grey.row<float>(y)[x] = 0.5f;
  const std::string constant = test::error_of([&] { shape_from_shading(grey); });
  EXPECT_TRUE(one_line(constant)) << constant;
  EXPECT_NE(constant.find("constant"), std::string::npos) << constant;
  EXPECT_TRUE(one_line(test::error_of([&] { estimate_light_direction(grey); })));
  Image black = make_image(32, 32, 1, PixelType::u8, ColorSpace::srgb);
  EXPECT_TRUE(one_line(test::error_of([&] { shape_from_shading(black); })));
  for (const Vec3f bad : {Vec3f{0.5f, 0.2f, -0.3f}, Vec3f{1, 0, 0}, Vec3f{0, 0, 0}}) {
    SfsOptions o;
    o.light = bad;
    for (const SfsMethod m : {SfsMethod::tsai_shah, SfsMethod::multiscale}) {
      o.method = m;
      const std::string e = test::error_of([&] { shape_from_shading(s.shading, o); });
      EXPECT_TRUE(one_line(e)) << e;
    }
  }
  SfsOptions o;
  o.light = light_from(0, 45);
  o.strength = 0;
  EXPECT_TRUE(one_line(test::error_of([&] { shape_from_shading(s.shading, o); })));
  o.strength = 1, o.iterations = -1;
  EXPECT_TRUE(one_line(test::error_of([&] { shape_from_shading(s.shading, o); })));
  Image nan = s.shading;
  nan.row<float>(3)[3] = std::nanf("");
  EXPECT_TRUE(one_line(test::error_of([&] { shape_from_shading(nan); })));
}

TEST(WeatherSfs, MethodNames) {
  EXPECT_EQ(parse_sfs_method("tsai-shah"), SfsMethod::tsai_shah);
  EXPECT_EQ(parse_sfs_method("multiscale"), SfsMethod::multiscale);
  EXPECT_FALSE(parse_sfs_method("sfs").has_value());
  EXPECT_EQ(sfs_method_name(SfsMethod::multiscale), "multiscale");
  EXPECT_EQ(SfsOptions{}.method, SfsMethod::multiscale);
}

}  // namespace
}  // namespace texforge
