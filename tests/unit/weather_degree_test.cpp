// weather/: weathering_degree_map, read_degree_seeds and degree_color_view on small synthetic
// images (the paper's chapter 5; real photos are in bench/weather_degree.sh).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include "core/error.hpp"
#include "io/io.hpp"
#include "test_util.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

using test::error_of;

constexpr uint8_t kPaint[3] = {60, 90, 140};   // a blue-grey paint
constexpr uint8_t kRust[3] = {150, 70, 30};    // an orange-brown rust

// W x H, column x blends paint -> rust linearly in sRGB (t = x / (W - 1)).
Image gradient(int w, int h) {
  Image im = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float t = float(x) / float(w - 1);
      for (int c = 0; c < 3; ++c) im.row<uint8_t>(y)[3 * x + c] = uint8_t(std::lround(kPaint[c] + t * (kRust[c] - kPaint[c])));
    }
  return im;
}

float degree_at(const DegreeResult& r, int x, int y) { return r.degree.row<float>(y)[x]; }
uint8_t class_at(const DegreeResult& r, int x, int y) { return r.seed_class.row<uint8_t>(y)[x]; }

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = (test::temp_dir("weather_degree") / name).string();
  std::ofstream(path) << text;
  return path;
}

TEST(WeatherDegree, SmoothingTurnsSpotsIntoTheLocalDegree) {
  // Spotty corrosion: pixel (x, y) is rust with probability x / 63, else paint (fixed RNG). Per
  // pixel the degree is ~0 or ~1; smoothed it follows the rust density, i.e. x.
  const int W = 64, H = 64;
  Image im = make_image(W, H, 3, PixelType::u8, ColorSpace::srgb);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const uint8_t* c = u(rng) < float(x) / float(W - 1) ? kRust : kPaint;
      for (int k = 0; k < 3; ++k) im.row<uint8_t>(y)[3 * x + k] = c[k];
    }
  DegreeSeeds seeds;
  for (int y = 0; y < H && (seeds.weathered.size() < 3 || seeds.clean.size() < 3); ++y) {
    if (im.row<uint8_t>(y)[3 * 63] == kRust[0] && seeds.weathered.size() < 3) seeds.weathered.push_back({63, y});
    if (im.row<uint8_t>(y)[0] == kPaint[0] && seeds.clean.size() < 3) seeds.clean.push_back({0, y});
  }
  // Per row, how far the degree is from the column's rust density, averaged.
  auto error_vs_density = [&](const DegreeResult& r) {
    double e = 0;
    for (int y = 8; y < H - 8; ++y)
      for (int x = 8; x < W - 8; ++x) e += std::abs(degree_at(r, x, y) - float(x) / float(W - 1));
    return e / double((H - 16) * (W - 16));
  };
  const DegreeResult raw = weathering_degree_map(im, seeds);
  DegreeOptions o;
  o.smooth = 4;
  const DegreeResult smooth = weathering_degree_map(im, seeds, o);
  EXPECT_GT(error_vs_density(raw), 0.3);          // ~binary: far from the density
  EXPECT_LT(error_vs_density(smooth), 0.15);      // close to it
  EXPECT_LT(error_vs_density(smooth), error_vs_density(raw) / 2);
  o.smooth = -1;  // auto: 64 / 64 = 1 pixel
  EXPECT_LT(error_vs_density(weathering_degree_map(im, seeds, o)), error_vs_density(raw));
  o.smooth = 2000;
  EXPECT_NE(error_of([&] { weathering_degree_map(im, seeds, o); }).find("smooth must be at most"), std::string::npos);
}

TEST(WeatherDegree, GradientIsMonotone) {
  const Image im = gradient(96, 6);
  const DegreeResult r = weathering_degree_map(im, {{{95, 2}}, {{0, 3}}});
  ASSERT_EQ(r.degree.width, 96);
  ASSERT_EQ(r.degree.type, PixelType::f32);
  EXPECT_EQ(r.unreachable_nodes, 0);
  EXPECT_GT(r.nodes, 40);  // one node per distinct colour
  EXPECT_GT(r.edges, r.nodes);
  for (int x = 1; x < 96; ++x) EXPECT_GE(degree_at(r, x, 1), degree_at(r, x - 1, 1)) << "x " << x;
  EXPECT_EQ(degree_at(r, 0, 0), 0.f);
  EXPECT_EQ(degree_at(r, 95, 5), 1.f);
  // The path runs along the gradient: the middle column is about half weathered.
  EXPECT_NEAR(degree_at(r, 48, 0), 0.5f, 0.12f);
  EXPECT_LT(degree_at(r, 24, 0), 0.4f);
  EXPECT_GT(degree_at(r, 72, 0), 0.6f);
  // Every row of one column has one colour, hence one degree.
  for (int y = 1; y < 6; ++y) EXPECT_EQ(degree_at(r, 30, y), degree_at(r, 30, 0));
}

TEST(WeatherDegree, SeedsAreExactAndExpand) {
  const Image im = gradient(64, 4);
  const DegreeSeeds seeds{{{63, 0}, {60, 1}}, {{0, 0}, {3, 2}}};
  const DegreeResult r = weathering_degree_map(im, seeds);
  for (const Pixel& p : seeds.weathered) {
    EXPECT_EQ(degree_at(r, p.x, p.y), 1.f);
    EXPECT_EQ(class_at(r, p.x, p.y), 2);
  }
  for (const Pixel& p : seeds.clean) {
    EXPECT_EQ(degree_at(r, p.x, p.y), 0.f);
    EXPECT_EQ(class_at(r, p.x, p.y), 1);
  }
  // lambda = 0.95: colours beyond the innermost seeds of a class join it (x < 3 and x > 60 here),
  // the middle is in neither set.
  EXPECT_EQ(class_at(r, 1, 3), 1);
  EXPECT_EQ(class_at(r, 62, 3), 2);
  EXPECT_EQ(class_at(r, 32, 3), 0);
  // Pixels in X1 / X0 have degree 1 / 0.
  for (int x = 0; x < 64; ++x) {
    if (class_at(r, x, 0) == 2) {
      EXPECT_EQ(degree_at(r, x, 0), 1.f);
    }
    if (class_at(r, x, 0) == 1) {
      EXPECT_EQ(degree_at(r, x, 0), 0.f);
    }
  }
  // A smaller lambda grows the sets.
  DegreeOptions wide;
  wide.lambda = 0.5f;
  const DegreeResult r2 = weathering_degree_map(im, seeds, wide);
  EXPECT_EQ(class_at(r2, 40, 0), 2);
  EXPECT_EQ(class_at(r2, 20, 0), 1);
}

TEST(WeatherDegree, LinearFloatAlbedoMatchesSrgb) {
  const Image im = gradient(48, 3);
  Image lin = make_image(48, 3, 3, PixelType::f32, ColorSpace::linear);
  for (size_t i = 0; i < im.data.size(); ++i)
    reinterpret_cast<float*>(lin.data.data())[i] = srgb_to_linear(float(im.data[i]) / 255.f);
  const DegreeSeeds seeds{{{47, 0}}, {{0, 0}}};
  const DegreeResult a = weathering_degree_map(im, seeds), b = weathering_degree_map(lin, seeds);
  for (int x = 0; x < 48; ++x) EXPECT_NEAR(degree_at(a, x, 1), degree_at(b, x, 1), 1e-3f) << "x " << x;
}

TEST(WeatherDegree, QuantisesToMaxNodes) {
  // 96 x 96 noisy gradient: ~9000 distinct colours, quantised to <= 200 nodes.
  Image im = gradient(96, 96);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.f, 3.f);
  for (uint8_t& v : im.data) v = uint8_t(std::clamp(float(v) + noise(rng), 0.f, 255.f));
  DegreeOptions o;
  o.max_nodes = 200;
  const DegreeResult r = weathering_degree_map(im, {{{95, 10}, {94, 80}}, {{0, 10}, {1, 50}}}, o);
  EXPECT_LE(r.nodes, 200);
  EXPECT_GT(r.nodes, 50);
  // Column means still rise from clean to weathered.
  auto column = [&](int x) {
    double s = 0;
    for (int y = 0; y < 96; ++y) s += degree_at(r, x, y);
    return s / 96;
  };
  EXPECT_LT(column(5), 0.15);
  EXPECT_GT(column(90), 0.85);
  for (int x = 10; x < 96; x += 10) EXPECT_GT(column(x), column(x - 10) - 0.02) << "x " << x;
  EXPECT_NEAR(column(48), 0.5, 0.15);
}

TEST(WeatherDegree, SeparatedClustersAreBridged) {
  // Two tight colour clusters with nothing between them: the epsilon rule leaves them apart, the
  // seeds' components are joined so both still grade (clean 0, weathered 1).
  Image im = make_image(40, 20, 3, PixelType::u8, ColorSpace::srgb);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> jitter(-2, 2);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 40; ++x)
      for (int c = 0; c < 3; ++c) im.row<uint8_t>(y)[3 * x + c] = uint8_t((x < 20 ? kPaint[c] : kRust[c]) + jitter(rng));
  const DegreeResult r = weathering_degree_map(im, {{{30, 10}}, {{5, 5}}});
  EXPECT_EQ(r.unreachable_nodes, 0);
  double left = 0, right = 0;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) left += degree_at(r, x, y), right += degree_at(r, x + 20, y);
  EXPECT_LT(left / 400, 0.25);
  EXPECT_GT(right / 400, 0.75);
}

TEST(WeatherDegree, OutliersTakeTheNearestConnectedDegree) {
  // A gradient plus a tight cluster of a far colour (bright green) no graph edge survives to: it
  // is unreachable from the seeds and copies the degree of the nearest connected node.
  Image im = gradient(64, 8);
  for (int x = 0; x < 6; ++x)
    for (int c = 0; c < 3; ++c) im.row<uint8_t>(7)[3 * (40 + x) + c] = uint8_t(c == 1 ? 250 - x : 20 + (c == 0 ? x : 0));
  const DegreeResult r = weathering_degree_map(im, {{{63, 0}}, {{0, 0}}});
  EXPECT_GE(r.unreachable_nodes, 1);
  for (int x = 40; x < 46; ++x) {
    EXPECT_GE(degree_at(r, x, 7), 0.f);
    EXPECT_LE(degree_at(r, x, 7), 1.f);
    EXPECT_EQ(class_at(r, x, 7), 0);
  }
}

TEST(WeatherDegree, ColorView) {
  DegreeResult r;
  r.degree = make_image(4, 1, 1, PixelType::f32, ColorSpace::linear);
  r.seed_class = make_image(4, 1, 1, PixelType::u8, ColorSpace::linear);
  float* d = reinterpret_cast<float*>(r.degree.data.data());
  d[0] = 1.f, d[1] = 0.f, d[2] = 0.25f, d[3] = 1.f;
  r.seed_class.data = {2, 1, 0, 0};
  const Image v = degree_color_view(r);
  ASSERT_EQ(v.channels, 3);
  ASSERT_EQ(v.type, PixelType::u8);
  const std::vector<uint8_t> want = {255, 0, 0, 0, 255, 0, 64, 64, 191, 255, 255, 0};
  EXPECT_EQ(v.data, want);
  // From a real map: the seeds are red / green.
  const DegreeResult m = weathering_degree_map(gradient(32, 2), {{{31, 0}}, {{0, 0}}});
  const Image mv = degree_color_view(m);
  EXPECT_EQ(mv.data[0], 0);
  EXPECT_EQ(mv.data[1], 255);
  EXPECT_EQ(mv.data[2], 0);
  EXPECT_EQ(mv.data[3 * 31], 255);
  EXPECT_EQ(mv.data[3 * 31 + 1], 0);
  EXPECT_EQ(mv.data[3 * 31 + 2], 0);
  EXPECT_NE(error_of([] { degree_color_view(DegreeResult{}); }), "no error");
}

TEST(WeatherDegree, ReadsJsonSeeds) {
  const std::string path = write_text("seeds.json", R"({"weathered": [[3, 4], [10, 0]], "clean": [[0, 7]]})");
  const DegreeSeeds s = read_degree_seeds(path);
  ASSERT_EQ(s.weathered.size(), 2u);
  ASSERT_EQ(s.clean.size(), 1u);
  EXPECT_EQ(s.weathered[0].x, 3);
  EXPECT_EQ(s.weathered[0].y, 4);
  EXPECT_EQ(s.weathered[1].x, 10);
  EXPECT_EQ(s.clean[0].x, 0);
  EXPECT_EQ(s.clean[0].y, 7);
}

TEST(WeatherDegree, RejectsBadJsonSeeds) {
  const struct {
    const char* name;
    const char* text;
    const char* message;
  } cases[] = {
      {"missing.json", R"({"weathered": [[1, 1]]})", "missing key \"clean\""},
      {"string.json", R"({"weathered": "here", "clean": [[1, 1]]})", "\"weathered\" must be an array"},
      {"triple.json", R"({"weathered": [[1, 1, 1]], "clean": [[1, 1]]})", "weathered[0] must be an [x, y] pair"},
      {"float.json", R"({"weathered": [[1, 1]], "clean": [[1.5, 1]]})", "clean[0] must hold two non-negative integers"},
      {"negative.json", R"({"weathered": [[1, -1]], "clean": [[1, 1]]})", "weathered[0] must hold two non-negative integers"},
      {"unknown.json", R"({"weathered": [[1, 1]], "clean": [[2, 2]], "cleen": []})", "unknown key \"cleen\""},
      {"array.json", R"([[1, 1]])", "expected an object"},
      {"broken.json", R"({"weathered": [[1, 1]], )", "not valid JSON"},
      {"empty.json", R"({"weathered": [], "clean": [[1, 1]]})", "no weathered seeds"},
  };
  for (const auto& c : cases) {
    const std::string path = write_text(c.name, c.text);
    const std::string e = error_of([&] { read_degree_seeds(path); });
    EXPECT_NE(e.find(c.message), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(c.name), std::string::npos) << c.name << ": " << e;  // names the file
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  EXPECT_NE(error_of([] { read_degree_seeds("/nonexistent/seeds.json"); }).find("/nonexistent/seeds.json"), std::string::npos);
}

TEST(WeatherDegree, ReadsScribbleSeeds) {
  Image s = make_image(8, 6, 3, PixelType::u8, ColorSpace::srgb);
  auto put = [&](int x, int y, uint8_t r, uint8_t g, uint8_t b) {
    uint8_t* p = s.row<uint8_t>(y) + 3 * x;
    p[0] = r, p[1] = g, p[2] = b;
  };
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) put(x, y, 120, 120, 120);  // grey photo-like background: ignored
  put(1, 2, 255, 0, 0);
  put(6, 5, 230, 30, 20);
  put(3, 0, 0, 255, 0);
  put(4, 4, 255, 255, 0);  // yellow: neither
  put(5, 1, 0, 0, 255);    // blue: neither
  const std::string path = (test::temp_dir("weather_degree") / "scribble.png").string();
  io::write_image(s, path);
  const DegreeSeeds seeds = read_degree_seeds(path);
  ASSERT_EQ(seeds.weathered.size(), 2u);
  ASSERT_EQ(seeds.clean.size(), 1u);
  EXPECT_EQ(seeds.weathered[0].x, 1);
  EXPECT_EQ(seeds.weathered[0].y, 2);
  EXPECT_EQ(seeds.weathered[1].x, 6);
  EXPECT_EQ(seeds.weathered[1].y, 5);
  EXPECT_EQ(seeds.clean[0].x, 3);
  EXPECT_EQ(seeds.clean[0].y, 0);
  // No green at all: an error naming the file.
  put(3, 0, 120, 120, 120);
  const std::string red_only = (test::temp_dir("weather_degree") / "red_only.png").string();
  io::write_image(s, red_only);
  const std::string e = error_of([&] { read_degree_seeds(red_only); });
  EXPECT_NE(e.find("red_only.png"), std::string::npos) << e;
  EXPECT_NE(e.find("no clean seeds"), std::string::npos) << e;
}

TEST(WeatherDegree, RejectsBadInput) {
  const Image im = gradient(16, 4);
  auto err = [&](const Image& image, const DegreeSeeds& seeds, DegreeOptions o = {}) {
    return error_of([&] { weathering_degree_map(image, seeds, o); });
  };
  auto has = [](const std::string& e, const char* what) {
    return e.find(what) != std::string::npos && e.find('\n') == std::string::npos;
  };
  EXPECT_TRUE(has(err(im, {{{16, 0}}, {{0, 0}}}), "weathered seed (16, 0) is outside the 16x4 albedo"));
  EXPECT_TRUE(has(err(im, {{{15, 0}}, {{0, -1}}}), "clean seed (0, -1) is outside"));
  EXPECT_TRUE(has(err(im, {{}, {}}), "no seeds"));
  EXPECT_TRUE(has(err(im, {{{15, 0}, {14, 0}}, {}}), "no clean seeds"));
  EXPECT_TRUE(has(err(im, {{}, {{0, 0}}}), "no weathered seeds"));
  EXPECT_TRUE(has(err(im, {{{15, 0}, {3, 1}}, {{3, 1}}}), "pixel (3, 1) is both a weathered and a clean seed"));
  EXPECT_TRUE(has(err(im, {{{15, 0}}, {{15, 3}}}), "have the same colour"));  // one column = one colour
  EXPECT_TRUE(has(err(Image{}, {{{0, 0}}, {{0, 0}}}), "empty"));
  const Image flat = make_image(16, 16, 3, PixelType::u8, ColorSpace::srgb);
  EXPECT_TRUE(has(err(flat, {{{15, 0}}, {{0, 0}}}), "constant"));
  Image nan = make_image(4, 4, 3, PixelType::f32, ColorSpace::linear);
  reinterpret_cast<float*>(nan.data.data())[3 * 5] = std::nanf("");
  EXPECT_TRUE(has(err(nan, {{{3, 3}}, {{0, 0}}}), "non-finite value at pixel (1, 1)"));
  DegreeOptions bad;
  bad.k = 0;
  EXPECT_TRUE(has(err(im, {{{15, 0}}, {{0, 0}}}, bad), "k must be"));
  bad = {};
  bad.lambda = 1.5f;
  EXPECT_TRUE(has(err(im, {{{15, 0}}, {{0, 0}}}, bad), "lambda"));
  bad = {};
  bad.max_nodes = 1;
  EXPECT_TRUE(has(err(im, {{{15, 0}}, {{0, 0}}}, bad), "max_nodes"));
}

}  // namespace
}  // namespace texforge
