#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <string>

#include "io/io.hpp"
#include "io/polygon.hpp"

namespace texforge {
namespace {

using io::detail::triangulate_polygon;
using Tris = std::vector<std::array<uint32_t, 3>>;

double signed_area_xy(const std::vector<Vec3f>& p, const std::array<uint32_t, 3>& t) {
  const Vec3f a = p[t[0]], b = p[t[1]], c = p[t[2]];
  return 0.5 * ((double(b.x) - a.x) * (double(c.y) - a.y) - (double(c.x) - a.x) * (double(b.y) - a.y));
}

double polygon_area_xy(const std::vector<Vec3f>& p) {
  double s = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec3f a = p[i], b = p[(i + 1) % p.size()];
    s += double(a.x) * b.y - double(b.x) * a.y;
  }
  return 0.5 * s;
}

Tris run(const std::vector<Vec3f>& p) {
  Tris out;
  std::vector<uint32_t> scratch;
  triangulate_polygon(p.data(), uint32_t(p.size()), out, scratch);
  return out;
}

// A valid triangulation of a simple CCW polygon: n-2 CCW triangles whose areas add up.
void expect_valid(const std::vector<Vec3f>& p, const Tris& t) {
  ASSERT_EQ(t.size(), p.size() - 2);
  double sum = 0;
  for (const auto& tri : t) {
    for (uint32_t i : tri) ASSERT_LT(i, p.size());
    const double a = signed_area_xy(p, tri);
    EXPECT_GE(a, -1e-9);
    sum += a;
  }
  EXPECT_NEAR(sum, polygon_area_xy(p), 1e-6 * std::abs(polygon_area_xy(p)) + 1e-9);
}

std::vector<Vec3f> circle(uint32_t n) {
  std::vector<Vec3f> p;
  for (uint32_t i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    p.push_back({float(std::cos(a)), float(std::sin(a)), 0.f});
  }
  return p;
}

TEST(Polygon, ConvexAndNonConvex) {
  expect_valid({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, run({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
  // L shape and a comb: reflex corners must not be cut across.
  const std::vector<Vec3f> l{{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  expect_valid(l, run(l));
  std::vector<Vec3f> comb{{0, 0, 0}, {9, 0, 0}};
  for (int k = 4; k >= 0; --k) {
    comb.push_back({float(2 * k + 1), 3, 0});
    comb.push_back({float(2 * k + 0.5), 1, 0});
    comb.push_back({float(2 * k), 3, 0});
  }
  comb.erase(comb.end() - 1);
  expect_valid(comb, run(comb));
}

TEST(Polygon, RandomStarShapedPolygons) {
  // Star-shaped polygons (increasing angles with gaps < pi, random radii) are simple and mostly
  // non-convex.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> radius(0.2, 1.0);
  for (int iter = 0; iter < 300; ++iter) {
    const uint32_t n = 4 + iter % 60;
    std::vector<double> angles(n);
    for (uint32_t i = 0; i < n; ++i) angles[i] = 2 * M_PI * (i + std::uniform_real_distribution<double>(0, 0.9)(rng)) / n;
    std::vector<Vec3f> p;
    for (double a : angles) {
      const double r = radius(rng);
      p.push_back({float(r * std::cos(a)), float(r * std::sin(a)), 0.f});
    }
    SCOPED_TRACE("iteration " + std::to_string(iter));
    expect_valid(p, run(p));
  }
}

TEST(Polygon, ClockwiseAndOtherPlanes) {
  // A clockwise L in the yz plane: triangles keep the polygon's own winding.
  std::vector<Vec3f> l{{0, 0, 0}, {0, 0, 2}, {0, 1, 2}, {0, 1, 1}, {0, 2, 1}, {0, 2, 0}};
  const Tris t = run(l);
  ASSERT_EQ(t.size(), 4u);
  for (const auto& tri : t) {
    const Vec3f a = l[tri[0]], b = l[tri[1]], c = l[tri[2]];
    const double nx = (double(b.y) - a.y) * (double(c.z) - a.z) - (double(b.z) - a.z) * (double(c.y) - a.y);
    EXPECT_LE(nx, 1e-9);  // same sign as the polygon's Newell normal (-x)
  }
}

TEST(Polygon, DegenerateInputStillGivesNMinus2Triangles) {
  std::vector<Vec3f> same(7, Vec3f{1, 1, 1});
  EXPECT_EQ(run(same).size(), 5u);
  std::vector<Vec3f> line;
  for (int i = 0; i < 9; ++i) line.push_back({float(i), 0, 0});
  EXPECT_EQ(run(line).size(), 7u);
}

// Regression: a self-intersecting face made ear clipping O(n^3) (found while reviewing the readers
// for fuzz timeouts): a shuffled 2000-gon took 68 ms, a 5000-gon (108 KB OFF file) 3.4 s.
TEST(Polygon, HugeOrSelfIntersectingFacesAreFast) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vec3f> big = circle(200000);
  expect_valid(big, run(big));  // convex: O(n)

  std::vector<Vec3f> shuffled = circle(20000);
  std::mt19937 rng(1);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const Tris t = run(shuffled);
  ASSERT_EQ(t.size(), shuffled.size() - 2);
  std::vector<int> used(shuffled.size(), 0);
  for (const auto& tri : t)
    for (uint32_t i : tri) used.at(i) = 1;
  EXPECT_EQ(std::accumulate(used.begin(), used.end(), 0), int(shuffled.size()));

  // The same through the OFF reader.
  std::string off = "OFF\n5000 1 0\n";
  const std::vector<Vec3f> c = circle(5000);
  for (const Vec3f& p : c) off += std::to_string(p.x) + " " + std::to_string(p.y) + " 0\n";
  std::vector<uint32_t> order(5000);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), rng);
  off += "5000";
  for (uint32_t i : order) off += " " + std::to_string(i);
  off += "\n";
  const Mesh m = io::read_mesh(off, io::MeshFormat::off, {"t.off", ""});
  EXPECT_EQ(m.triangles.size(), 4998u);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 5.0);  // was 6 s in Release before the fix; generous for sanitizer builds
}

}  // namespace
}  // namespace texforge
