// Flattening methods on generated charts: a flat grid with irregular vertices, a spherical cap, an
// open cylinder piece, a bumpy height field and a flat grid with a near-degenerate sliver. The
// metrics (edge lengths, corner angles, Sander stretch, symmetric Dirichlet) are computed here from
// positions and UVs, independently of the code under test; flips use the exact orient2d.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <optional>
#include <string>

#include "topology/topology.hpp"
#include "unwrap/chart.hpp"
#include "unwrap/flatten.hpp"
#include "unwrap/flatten_util.hpp"
#include "unwrap/predicates.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr double kPi = std::numbers::pi;

// Deterministic hash noise in [-1, 1] (portable, unlike <random> distributions).
double noise(uint32_t i, uint32_t salt) {
  uint64_t x = (uint64_t(i) << 32 | salt) * 0x9E3779B97F4A7C15ull;
  x ^= x >> 29, x *= 0xBF58476D1CE4E5B9ull, x ^= x >> 32;
  return double(x >> 11) / double(1ull << 52) - 1.0;
}

// An nx x ny grid of quads over (s, t) in [0,1]^2 mapped by `f`, two CCW triangles per quad with
// the diagonal chosen by noise (irregular valences when `mixed_diagonals`).
Mesh grid(uint32_t nx, uint32_t ny, const std::function<Vec3d(double, double)>& f, bool mixed_diagonals = true) {
  Mesh m;
  for (uint32_t j = 0; j <= ny; ++j)
    for (uint32_t i = 0; i <= nx; ++i) {
      const Vec3d p = f(double(i) / nx, double(j) / ny);
      m.positions.push_back({float(p.x), float(p.y), float(p.z)});
    }
  auto id = [&](uint32_t i, uint32_t j) { return j * (nx + 1) + i; };
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) {
      const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (mixed_diagonals && noise(a, 7) > 0) {
        m.triangles.push_back({a, b, d}), m.triangles.push_back({b, c, d});
      } else {
        m.triangles.push_back({a, b, c}), m.triangles.push_back({a, c, d});
      }
    }
  return m;
}

DiskChart chart_of(const Mesh& m) {
  const Topology topo = build_topology(m);
  std::vector<uint32_t> faces(m.triangles.size());
  for (uint32_t f = 0; f < faces.size(); ++f) faces[f] = f;
  std::optional<DiskChart> c = DiskChart::build(m, topo, faces);
  if (!c) throw std::runtime_error("test chart is not a disk");
  return *c;
}

// Flat 2 x 1.5 grid in z = 0 with interior vertices jittered by up to 0.3 cells.
DiskChart flat_chart(uint32_t n = 12) {
  Mesh m = grid(n, n, [](double s, double t) { return Vec3d{2 * s, 1.5 * t, 0}; });
  for (uint32_t j = 1; j < n; ++j)
    for (uint32_t i = 1; i < n; ++i) {
      Vec3f& p = m.positions[j * (n + 1) + i];
      p.x += float(0.3 * 2.0 / n * noise(j * (n + 1) + i, 1));
      p.y += float(0.3 * 1.5 / n * noise(j * (n + 1) + i, 2));
    }
  return chart_of(m);
}

// Spherical cap of polar radius 70 degrees on the unit sphere: the square grid mapped onto the disk
// (elliptical map), the disk radius r mapped to the polar angle r * 70 degrees.
DiskChart cap_chart(uint32_t n = 16) {
  return chart_of(grid(n, n, [](double s, double t) {
    const double x = 2 * s - 1, y = 2 * t - 1;
    const double dx = x * std::sqrt(1 - y * y / 2), dy = y * std::sqrt(1 - x * x / 2);
    const double r = std::sqrt(dx * dx + dy * dy), th = std::atan2(dy, dx), phi = r * 70.0 * kPi / 180;
    return Vec3d{std::sin(phi) * std::cos(th), std::sin(phi) * std::sin(th), std::cos(phi)};
  }));
}

// 270 degrees of a unit cylinder of height 2, cut open along a generator: developable.
DiskChart cylinder_chart() {
  return chart_of(grid(24, 8, [](double s, double t) {
    const double th = s * 1.5 * kPi;
    return Vec3d{std::cos(th), std::sin(th), 2 * t};
  }));
}

DiskChart bumpy_chart(uint32_t n = 20) {
  return chart_of(grid(n, n, [](double s, double t) {
    const double x = 2 * s - 1, y = 2 * t - 1;
    return Vec3d{x, y, 0.2 * std::sin(3 * x) * std::cos(2 * y) + 0.1 * std::sin(5 * y)};
  }));
}

// A regular flat grid with one interior vertex moved to 1e-7 of the middle of an edge of its ring:
// a near-zero-area sliver and an angle of almost 180 degrees.
DiskChart sliver_chart() {
  const uint32_t n = 8;
  Mesh m = grid(n, n, [](double s, double t) { return Vec3d{s, t, 0}; }, false);
  // Vertex (4,4) has ring vertices (5,4) and (5,5) (diagonal a-c split): move it near their middle.
  const uint32_t v = 4 * (n + 1) + 4;
  m.positions[v] = {5.0f / n - 1e-7f, 4.5f / n, 0};
  return chart_of(m);
}

Vec3d pos(const DiskChart& c, uint32_t v) { return c.positions()[v]; }

double max_edge_length_error(const DiskChart& c, const UV& uv) {
  double worst = 0;
  for (const Tri& t : c.triangles())
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      const double l3 = length(pos(c, b) - pos(c, a));
      const Vec2d d = uv[b] - uv[a];
      worst = std::max(worst, std::abs(std::sqrt(d.x * d.x + d.y * d.y) - l3) / l3);
    }
  return worst;
}

uint32_t flips(const DiskChart& c, const UV& uv) {
  uint32_t n = 0;
  for (const Tri& t : c.triangles()) n += orient2d(uv[t[0]], uv[t[1]], uv[t[2]]) <= 0;
  return n;
}

struct Metrics {
  double angle_rms_deg = 0, l2_stretch = 0, area_distortion = 0, sym_dirichlet = 0;
};

// Angles over all corners; Sander L2 stretch and area-weighted mean |log(A_uv/A_3d)| and symmetric
// Dirichlet (sigma1^2 + sigma2^2 + sigma1^-2 + sigma2^-2) / 4, all after scaling the UV area to
// the 3D area.
Metrics metrics(const DiskChart& c, const UV& uv) {
  double a3 = 0, auv = 0;
  for (const Tri& t : c.triangles()) {
    a3 += 0.5 * length(cross(pos(c, t[1]) - pos(c, t[0]), pos(c, t[2]) - pos(c, t[0])));
    auv += 0.5 * cross(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]);
  }
  const double scale = std::sqrt(a3 / auv);
  Metrics m;
  double angle_sq = 0, stretch_sq = 0, sd = 0, area_log = 0;
  for (const Tri& t : c.triangles()) {
    Vec2d q[3];
    for (int k = 0; k < 3; ++k) q[k] = uv[t[k]] * scale;
    for (int k = 0; k < 3; ++k) {
      const Vec3d e1 = pos(c, t[(k + 1) % 3]) - pos(c, t[k]), e2 = pos(c, t[(k + 2) % 3]) - pos(c, t[k]);
      const Vec2d f1 = q[(k + 1) % 3] - q[k], f2 = q[(k + 2) % 3] - q[k];
      const double d = std::atan2(length(cross(e1, e2)), dot(e1, e2)) -
                       std::atan2(std::abs(cross(f1, f2)), f1.x * f2.x + f1.y * f2.y);
      angle_sq += d * d;
    }
    const double A3 = 0.5 * length(cross(pos(c, t[1]) - pos(c, t[0]), pos(c, t[2]) - pos(c, t[0])));
    const double Auv2 = cross(q[1] - q[0], q[2] - q[0]);
    const Vec3d ss = (pos(c, t[0]) * (q[1].y - q[2].y) + pos(c, t[1]) * (q[2].y - q[0].y) + pos(c, t[2]) * (q[0].y - q[1].y)) * (1 / Auv2);
    const Vec3d st = (pos(c, t[0]) * (q[2].x - q[1].x) + pos(c, t[1]) * (q[0].x - q[2].x) + pos(c, t[2]) * (q[1].x - q[0].x)) * (1 / Auv2);
    const double a = dot(ss, ss), b = dot(ss, st), cc = dot(st, st);
    stretch_sq += A3 * 0.5 * (a + cc);
    sd += A3 * ((a + cc) + (a + cc) / (a * cc - b * b)) / 4;
    area_log += A3 * std::abs(std::log(0.5 * Auv2 / A3));
  }
  m.angle_rms_deg = std::sqrt(angle_sq / (3.0 * c.face_count())) * 180 / kPi;
  m.l2_stretch = std::sqrt(stretch_sq / a3);
  m.sym_dirichlet = sd / a3;
  m.area_distortion = area_log / a3;
  return m;
}

bool all_finite(const DiskChart& c, const UV& uv) {
  if (uv.size() != c.vertex_count()) return false;
  for (const Vec2d& q : uv)
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) return false;
  return true;
}

TEST(Flatten, FlatGridIsReproducedIsometrically) {
  const DiskChart c = flat_chart();
  const std::pair<const char*, UV> results[] = {
      {"lscm", lscm(c)},
      {"dcp", dcp(c)},
      {"authalic", authalic(c)},
      {"arap", arap(c, 10)},
      {"slim", slim(c, 60)},
      {"planar z", planar(c, {0, 0, 1})},
      {"planar -z", planar(c, {0, 0, -1})},
      {"planar best fit", planar(c, {0, 0, 0})},
      {"perspective on axis", perspective(c, {1, 0.75, 4})},
  };
  for (const auto& [name, uv] : results) {
    ASSERT_TRUE(all_finite(c, uv)) << name;
    const double tol = std::string(name) == "slim" ? 1e-5 : 1e-6;
    EXPECT_LT(max_edge_length_error(c, uv), tol) << name;
    EXPECT_EQ(flips(c, uv), 0u) << name << ": a mirrored or folded copy is not the grid";
  }
  for (uint32_t it : {5u, 10u, 20u, 40u})
    std::printf("  slim from Tutte, %u iterations: max edge length error %.2e\n", it, max_edge_length_error(c, slim(c, it)));
  // The fixed-boundary maps put a square on a circle: not isometric.
  EXPECT_GT(max_edge_length_error(c, fixed_boundary(c, BoundaryWeights::floater)), 0.05);
}

// Conformal maps reproduce a developable chart up to scale (the pins are placed at their 3D chord
// distance, not their distance in the development); ARAP up to rigid motion.
TEST(Flatten, DevelopableCylinderIsReproducedIsometrically) {
  const DiskChart c = cylinder_chart();
  for (const auto& [name, uv] : {std::pair{"lscm", lscm(c)}, {"dcp", dcp(c)}, {"arap", arap(c, 10)}}) {
    ASSERT_TRUE(all_finite(c, uv)) << name;
    double lo = 1e300, hi = 0;
    for (const Tri& t : c.triangles())
      for (int k = 0; k < 3; ++k) {
        const Vec2d d = uv[t[(k + 1) % 3]] - uv[t[k]];
        const double ratio = std::hypot(d.x, d.y) / length(pos(c, t[(k + 1) % 3]) - pos(c, t[k]));
        lo = std::min(lo, ratio), hi = std::max(hi, ratio);
      }
    EXPECT_LT(hi / lo - 1, 1e-5) << name;  // one scale for every edge (float positions)
    if (std::string(name) == "arap") {
      EXPECT_LT(max_edge_length_error(c, uv), 1e-5);
    }
    EXPECT_EQ(flips(c, uv), 0u) << name;
  }
}

TEST(Flatten, ConvexCombinationMapsNeverFlipAndPutTheBoundaryOnTheAreaCircle) {
  const std::pair<const char*, DiskChart> charts[] = {
      {"flat", flat_chart()}, {"cap", cap_chart()}, {"cylinder", cylinder_chart()},
      {"bumpy", bumpy_chart()}, {"sliver", sliver_chart()}};
  for (const auto& [cname, c] : charts) {
    const double radius = std::sqrt(c.area() / kPi);
    double perimeter = 0;
    const auto& b = c.boundary();
    for (size_t k = 0; k < b.size(); ++k) perimeter += length(pos(c, b[(k + 1) % b.size()]) - pos(c, b[k]));
    for (BoundaryWeights w : {BoundaryWeights::uniform, BoundaryWeights::floater, BoundaryWeights::mean_value}) {
      const UV uv = fixed_boundary(c, w);
      ASSERT_TRUE(all_finite(c, uv)) << cname << " " << int(w);
      EXPECT_EQ(flips(c, uv), 0u) << cname << " weights " << int(w);
      // Boundary: on the circle, and each boundary edge's angle proportional to its 3D length.
      for (size_t k = 0; k < b.size(); ++k) {
        const Vec2d p = uv[b[k]], q = uv[b[(k + 1) % b.size()]];
        EXPECT_NEAR(std::hypot(p.x, p.y), radius, 1e-12 * radius);
        double dth = std::atan2(q.y, q.x) - std::atan2(p.y, p.x);
        if (dth < 0) dth += 2 * kPi;
        EXPECT_NEAR(dth, 2 * kPi * length(pos(c, b[(k + 1) % b.size()]) - pos(c, b[k])) / perimeter, 1e-9);
      }
    }
  }
}

TEST(Flatten, TutteInteriorVerticesAreTheMeanOfTheirNeighbours) {
  const DiskChart c = bumpy_chart();
  const UV uv = fixed_boundary(c, BoundaryWeights::uniform);
  ASSERT_TRUE(all_finite(c, uv));
  std::vector<std::vector<uint32_t>> nb(c.vertex_count());
  for (const Tri& t : c.triangles())
    for (int k = 0; k < 3; ++k) nb[t[k]].push_back(t[(k + 1) % 3]), nb[t[k]].push_back(t[(k + 2) % 3]);
  for (uint32_t v = 0; v < c.vertex_count(); ++v) {
    if (c.on_boundary(v)) continue;
    std::sort(nb[v].begin(), nb[v].end());
    nb[v].erase(std::unique(nb[v].begin(), nb[v].end()), nb[v].end());
    Vec2d mean{0, 0};
    for (uint32_t u : nb[v]) mean = mean + uv[u] * (1.0 / nb[v].size());
    EXPECT_NEAR(uv[v].x, mean.x, 1e-10);
    EXPECT_NEAR(uv[v].y, mean.y, 1e-10);
  }
}

// Floater, mean-value and cotangent weights reproduce linear functions: with the flat grid's own
// (convex) boundary fixed, they give back the grid. Uniform weights do not (irregular vertices).
TEST(Flatten, ShapePreservingWeightsHaveLinearPrecision) {
  const DiskChart c = flat_chart();
  UV truth(c.vertex_count());
  for (uint32_t v = 0; v < c.vertex_count(); ++v) truth[v] = {pos(c, v).x, pos(c, v).y};
  for (BoundaryWeights w : {BoundaryWeights::floater, BoundaryWeights::mean_value, BoundaryWeights::cotangent}) {
    const UV uv = solve_fixed_boundary(c, interior_weights(c, w), truth, w == BoundaryWeights::cotangent);
    ASSERT_TRUE(all_finite(c, uv));
    double err = 0;
    for (uint32_t v = 0; v < c.vertex_count(); ++v) err = std::max(err, std::hypot(uv[v].x - truth[v].x, uv[v].y - truth[v].y));
    EXPECT_LT(err, 1e-9) << int(w);
  }
  const UV tutte = solve_fixed_boundary(c, interior_weights(c, BoundaryWeights::uniform), truth, true);
  double err = 0;
  for (uint32_t v = 0; v < c.vertex_count(); ++v) err = std::max(err, std::hypot(tutte[v].x - truth[v].x, tutte[v].y - truth[v].y));
  EXPECT_GT(err, 1e-3);
}

TEST(Flatten, DcpEqualsLscm) {
  for (const DiskChart& c : {cap_chart(), bumpy_chart(), cylinder_chart(), flat_chart(), sliver_chart()}) {
    const UV a = lscm(c), b = dcp(c);
    ASSERT_TRUE(all_finite(c, a));
    ASSERT_TRUE(all_finite(c, b));
    double extent = 0, diff = 0;
    for (uint32_t v = 0; v < c.vertex_count(); ++v) {
      extent = std::max({extent, std::abs(a[v].x), std::abs(a[v].y)});
      diff = std::max(diff, std::hypot(a[v].x - b[v].x, a[v].y - b[v].y));
    }
    std::printf("  |dcp - lscm| / extent = %.2e\n", diff / extent);
    EXPECT_LT(diff, 1e-6 * extent);
  }
}

TEST(Flatten, DistortionOnTheCap) {
  const DiskChart c = cap_chart();
  const std::pair<const char*, UV> results[] = {
      {"lscm", lscm(c)},
      {"dcp", dcp(c)},
      {"authalic", authalic(c)},
      {"harmonic", fixed_boundary(c, BoundaryWeights::cotangent)},
      {"tutte", fixed_boundary(c, BoundaryWeights::uniform)},
      {"floater", fixed_boundary(c, BoundaryWeights::floater)},
      {"mean-value", fixed_boundary(c, BoundaryWeights::mean_value)},
      {"stretch", stretch_minimizing(c, 10)},
      {"arap", arap(c, 10)},
      {"slim", slim(c, 20)},
      {"planar", planar(c, {0, 0, 0})},
      {"perspective", perspective(c, {0, 0, 30})},
  };
  std::vector<Metrics> m;
  for (const auto& [name, uv] : results) {
    ASSERT_TRUE(all_finite(c, uv)) << name;
    EXPECT_EQ(flips(c, uv), 0u) << name;
    m.push_back(metrics(c, uv));
    std::printf("  cap %-12s angle RMS %6.3f deg  L2 stretch %.4f  area |log| %.4f  sym. Dirichlet %.4f\n", name,
                m.back().angle_rms_deg, m.back().l2_stretch, m.back().area_distortion, m.back().sym_dirichlet);
  }
  const Metrics &lscm_m = m[0], &floater_m = m[5], &stretch_m = m[7], &arap_m = m[8],
                &slim_m = m[9];
  // Conformal maps have the smallest angle error; ARAP and SLIM trade angles for isometry.
  EXPECT_LT(lscm_m.angle_rms_deg, arap_m.angle_rms_deg);
  EXPECT_LT(arap_m.l2_stretch, lscm_m.l2_stretch);
  EXPECT_LT(arap_m.sym_dirichlet, lscm_m.sym_dirichlet);
  EXPECT_LT(slim_m.l2_stretch, lscm_m.l2_stretch);
  EXPECT_LT(slim_m.sym_dirichlet, lscm_m.sym_dirichlet);
  EXPECT_LT(slim_m.sym_dirichlet, arap_m.sym_dirichlet);  // what SLIM minimizes
  EXPECT_LT(stretch_m.l2_stretch, floater_m.l2_stretch);
}

TEST(Flatten, SlimNeverIntroducesFlips) {
  for (const DiskChart& c : {cap_chart(), bumpy_chart(), cylinder_chart(), sliver_chart()}) {
    // From Tutte, from a flip-free Floater start, and from a start with flips (ignored: Tutte).
    const UV floater = fixed_boundary(c, BoundaryWeights::floater);
    ASSERT_EQ(flips(c, floater), 0u);
    UV folded = floater;
    std::swap(folded[c.triangles()[0][0]], folded[c.triangles()[0][1]]);
    ASSERT_GT(flips(c, folded), 0u);
    const UV* starts[] = {nullptr, &floater, &folded};
    for (uint32_t it : {1u, 3u, 20u}) {
      for (const UV* start : starts) {
        const UV uv = slim(c, it, start);
        ASSERT_TRUE(all_finite(c, uv));
        EXPECT_EQ(flips(c, uv), 0u) << it;
      }
    }
    // The energy falls: SLIM's result beats its start on symmetric Dirichlet.
    EXPECT_LT(metrics(c, slim(c, 20, &floater)).sym_dirichlet, metrics(c, floater).sym_dirichlet);
  }
}

TEST(Flatten, SliverGivesNoNaN) {
  const DiskChart c = sliver_chart();
  const std::pair<const char*, UV> results[] = {
      {"lscm", lscm(c)},
      {"dcp", dcp(c)},
      {"authalic", authalic(c)},
      {"harmonic", fixed_boundary(c, BoundaryWeights::cotangent)},
      {"tutte", fixed_boundary(c, BoundaryWeights::uniform)},
      {"floater", fixed_boundary(c, BoundaryWeights::floater)},
      {"mean-value", fixed_boundary(c, BoundaryWeights::mean_value)},
      {"stretch", stretch_minimizing(c, 10)},
      {"arap", arap(c, 10)},
      {"slim", slim(c, 20)},
      {"planar", planar(c, {0, 0, 0})},
      {"perspective", perspective(c, {0.5, 0.5, 2})},
  };
  for (const auto& [name, uv] : results) {
    EXPECT_TRUE(uv.empty() || all_finite(c, uv)) << name;
    EXPECT_FALSE(uv.empty()) << name;
    if (!uv.empty()) std::printf("  sliver %-12s flips %u\n", name, flips(c, uv));
  }
}

TEST(Flatten, ProjectionsKeepTheWinding) {
  // A flat grid tilted out of every axis plane: the best-fit plane reproduces it; any axis keeps
  // the winding (counter-clockwise UV area) whichever way the axis points.
  Mesh m = grid(10, 10, [](double s, double t) { return Vec3d{s, t, 0.3 * s + 0.5 * t}; });
  const DiskChart c = chart_of(m);
  EXPECT_LT(max_edge_length_error(c, planar(c, {0, 0, 0})), 1e-6);
  for (Vec3d axis : {Vec3d{0, 0, 1}, Vec3d{0, 0, -1}, Vec3d{1, 0, 0.2}, Vec3d{-0.3, -0.5, 1}}) {
    const UV uv = planar(c, axis);
    ASSERT_TRUE(all_finite(c, uv));
    EXPECT_EQ(flips(c, uv), 0u);
  }
  // Perspective from the front and from behind the chart's plane (the normal is turned).
  for (Vec3d eye : {Vec3d{0.5, 0.5, 3}, Vec3d{0.5, 0.5, -3}}) {
    const UV uv = perspective(c, eye);
    ASSERT_TRUE(all_finite(c, uv));
    EXPECT_EQ(flips(c, uv), 0u);
  }
  EXPECT_TRUE(planar(c, {NAN, 0, 0}).empty());
}

// Perspective against the central projection written out here: p -> e + (p - e) |c - e|^2 /
// ((p - e) . (c - e)), c the area-weighted centroid; distances between images are frame-free. The
// projected winding flips exactly where a triangle faces away from the eye.
TEST(Flatten, PerspectiveMatchesCentralProjection) {
  const DiskChart c = cap_chart();
  const Vec3d eye{0.1, -0.2, 4};
  const UV uv = perspective(c, eye);
  ASSERT_TRUE(all_finite(c, uv));
  Vec3d centre{0, 0, 0};
  double area = 0;
  for (const Tri& t : c.triangles()) {
    const double a = length(cross(pos(c, t[1]) - pos(c, t[0]), pos(c, t[2]) - pos(c, t[0])));
    centre = centre + (pos(c, t[0]) + pos(c, t[1]) + pos(c, t[2])) * (a / 3), area += a;
  }
  centre = centre * (1 / area);
  auto image = [&](uint32_t v) {
    const Vec3d r = pos(c, v) - eye, d = centre - eye;
    return eye + r * (dot(d, d) / dot(r, d));
  };
  for (uint32_t v = 1; v < c.vertex_count(); ++v) {
    const Vec2d b = uv[v] - uv[0];
    EXPECT_NEAR(length(image(v) - image(0)), std::hypot(b.x, b.y), 1e-9);
  }
  uint32_t back_facing = 0;
  for (const Tri& t : c.triangles())
    back_facing += dot(cross(pos(c, t[1]) - pos(c, t[0]), pos(c, t[2]) - pos(c, t[0])), eye - pos(c, t[0])) <= 0;
  EXPECT_EQ(flips(c, uv), back_facing);
  EXPECT_LT(back_facing, 10u);  // the steep slivers at the corners of the square-to-disk map
  EXPECT_TRUE(perspective(c, {0, 0, 0.9}).empty());  // the eye inside the cap: points behind it
}

TEST(Flatten, DispatchReachesEveryImplementedMethod) {
  const DiskChart c = bumpy_chart(8);
  for (FlattenMethod method : {FlattenMethod::lscm, FlattenMethod::dcp, FlattenMethod::authalic, FlattenMethod::harmonic,
                               FlattenMethod::tutte, FlattenMethod::floater, FlattenMethod::mean_value,
                               FlattenMethod::stretch, FlattenMethod::arap, FlattenMethod::slim, FlattenMethod::planar,
                               FlattenMethod::perspective}) {
    FlattenOptions o;
    o.method = method;
    o.eye = {0, 0, 5};
    const UV uv = flatten(c, o);
    EXPECT_TRUE(all_finite(c, uv)) << flatten_method_name(method);
    EXPECT_EQ(flips(c, uv), 0u) << flatten_method_name(method);
  }
}

// One triangle (no interior vertex, no free variable beyond the third vertex) and a 2 x 1 strip.
TEST(Flatten, TinyChartsFlattenWithoutFlips) {
  Mesh one;
  one.positions = {{0, 0, 0}, {1, 0, 0}, {0.2f, 0.7f, 0.1f}};
  one.triangles = {{0, 1, 2}};
  for (const DiskChart& c : {chart_of(one), chart_of(grid(2, 1, [](double s, double t) { return Vec3d{s, t, s * t}; }))}) {
    for (FlattenMethod method : {FlattenMethod::lscm, FlattenMethod::dcp, FlattenMethod::authalic,
                                 FlattenMethod::harmonic, FlattenMethod::tutte, FlattenMethod::floater,
                                 FlattenMethod::mean_value, FlattenMethod::stretch, FlattenMethod::arap,
                                 FlattenMethod::slim, FlattenMethod::planar}) {
      FlattenOptions o;
      o.method = method;
      const UV uv = flatten(c, o);
      ASSERT_TRUE(all_finite(c, uv)) << flatten_method_name(method);
      EXPECT_EQ(flips(c, uv), 0u) << flatten_method_name(method);
    }
  }
}

TEST(Flatten, TimesOnA20kTriangleChart) {
  const DiskChart c = bumpy_chart(100);
  ASSERT_EQ(c.face_count(), 20000u);
  using Clock = std::chrono::steady_clock;
  const std::pair<const char*, std::function<UV()>> methods[] = {
      {"lscm", [&] { return lscm(c); }},
      {"dcp", [&] { return dcp(c); }},
      {"authalic", [&] { return authalic(c); }},
      {"harmonic", [&] { return fixed_boundary(c, BoundaryWeights::cotangent); }},
      {"tutte", [&] { return fixed_boundary(c, BoundaryWeights::uniform); }},
      {"floater", [&] { return fixed_boundary(c, BoundaryWeights::floater); }},
      {"mean-value", [&] { return fixed_boundary(c, BoundaryWeights::mean_value); }},
      {"stretch", [&] { return stretch_minimizing(c, 10); }},
      {"arap", [&] { return arap(c, 10); }},
      {"slim", [&] { return slim(c, 20); }},
      {"planar", [&] { return planar(c, {0, 0, 0}); }},
  };
  for (const auto& [name, run] : methods) {
    const auto t0 = Clock::now();
    const UV uv = run();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    ASSERT_TRUE(all_finite(c, uv)) << name;
    const Metrics m = metrics(c, uv);
    std::printf("  20k %-12s %8.1f ms  flips %u  angle RMS %6.3f deg  L2 stretch %.4f\n", name, ms, flips(c, uv),
                m.angle_rms_deg, m.l2_stretch);
  }
}

}  // namespace
}  // namespace texforge::unwrap_impl
