// ABF++ and linear ABF on generated charts: exactness on flat charts, the angle constraints on a
// curved one, angle distortion against LSCM, no flips, no NaN on slivers, timings.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <numeric>
#include <random>

#include "topology/topology.hpp"
#include "unwrap/abf.hpp"
#include "unwrap/chart.hpp"
#include "unwrap/flatten.hpp"
#include "unwrap/predicates.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr double kPi = std::numbers::pi;

// An (nx x ny)-vertex grid over [0,1]^2, interior vertices jittered by up to `jitter` of the
// spacing, each quad split along a random diagonal, lifted to 3D by `lift` (counter-clockwise in
// the (x, y) plane).
Mesh grid_mesh(uint32_t nx, uint32_t ny, double jitter, uint32_t seed,
               const std::function<Vec3d(double, double)>& lift) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mesh m;
  const double hx = 1.0 / (nx - 1), hy = 1.0 / (ny - 1);
  for (uint32_t j = 0; j < ny; ++j)
    for (uint32_t i = 0; i < nx; ++i) {
      double x = i * hx, y = j * hy;
      if (i > 0 && j > 0 && i + 1 < nx && j + 1 < ny) x += jitter * hx * u(rng), y += jitter * hy * u(rng);
      const Vec3d p = lift(x, y);
      m.positions.push_back({float(p.x), float(p.y), float(p.z)});
    }
  for (uint32_t j = 0; j + 1 < ny; ++j)
    for (uint32_t i = 0; i + 1 < nx; ++i) {
      const uint32_t a = j * nx + i, b = a + 1, c = a + nx + 1, d = a + nx;
      if (rng() & 1) {
        m.triangles.push_back({a, b, c}), m.triangles.push_back({a, c, d});
      } else {
        m.triangles.push_back({a, b, d}), m.triangles.push_back({b, c, d});
      }
    }
  return m;
}

// A spherical cap: the hexagonal lattice disk of radius k (6 k^2 triangles), jittered, mapped
// azimuthally-equidistantly onto a unit sphere up to `theta_max` from the pole.
Mesh cap_mesh(int k, double theta_max, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  Mesh m;
  std::vector<int> id((2 * k + 1) * (2 * k + 1), -1);
  auto index = [&](int q, int r) -> int& { return id[(q + k) * (2 * k + 1) + (r + k)]; };
  auto inside = [&](int q, int r) { return std::abs(q) <= k && std::abs(r) <= k && std::abs(q + r) <= k; };
  for (int q = -k; q <= k; ++q)
    for (int r = -k; r <= k; ++r) {
      if (!inside(q, r)) continue;
      const bool rim = std::abs(q) == k || std::abs(r) == k || std::abs(q + r) == k;
      double x = q + 0.5 * r, y = std::sqrt(3.0) / 2 * r;
      if (!rim) x += u(rng), y += u(rng);
      const double rho = std::hypot(x, y) / k, phi = std::atan2(y, x), th = rho * theta_max;
      index(q, r) = int(m.positions.size());
      const double st = std::sin(th);
      m.positions.push_back({float(st * std::cos(phi)), float(st * std::sin(phi)), float(std::cos(th))});
    }
  for (int q = -k; q <= k; ++q)
    for (int r = -k; r <= k; ++r) {
      if (inside(q, r) && inside(q + 1, r) && inside(q, r + 1))
        m.triangles.push_back({uint32_t(index(q, r)), uint32_t(index(q + 1, r)), uint32_t(index(q, r + 1))});
      if (inside(q + 1, r) && inside(q + 1, r + 1) && inside(q, r + 1))
        m.triangles.push_back({uint32_t(index(q + 1, r)), uint32_t(index(q + 1, r + 1)), uint32_t(index(q, r + 1))});
    }
  return m;
}

Vec3d tilted_plane(double x, double y) {
  // An orthonormal frame (e1, e2) of a tilted plane through (0.3, -0.2, 0.5).
  const Vec3d e1 = normalized(Vec3d{1, 2, 2}), e2 = normalized(cross(Vec3d{0, 0, 1}, e1) * -1.0);
  const Vec3d e2o = normalized(e2 - e1 * dot(e2, e1));
  return Vec3d{0.3, -0.2, 0.5} + e1 * x + e2o * y;
}
Vec3d cylinder(double x, double y) { return {std::cos(1.5 * kPi * x), std::sin(1.5 * kPi * x), 2.0 * y}; }
Vec3d saddle(double x, double y) {
  const double s = 2 * x - 1, t = 2 * y - 1;
  return {s, t, 0.6 * (s * s - t * t)};
}

DiskChart chart_of(const Mesh& m) {
  const Topology topo = build_topology(m);
  std::vector<uint32_t> faces(m.triangles.size());
  std::iota(faces.begin(), faces.end(), 0u);
  std::optional<DiskChart> c = DiskChart::build(m, topo, faces);
  EXPECT_TRUE(c.has_value());
  return std::move(*c);
}

// The angle of corner (p at a, towards b and c) in radians; computed here, not by the library.
double angle3(Vec3d a, Vec3d b, Vec3d c) { return std::atan2(length(cross(b - a, c - a)), dot(b - a, c - a)); }
double angle2(Vec2d a, Vec2d b, Vec2d c) {
  const Vec2d u = b - a, v = c - a;
  return std::atan2(std::abs(cross(u, v)), u.x * v.x + u.y * v.y);
}

// RMS over all corners of (UV angle - 3D angle), in degrees.
double angle_rms_deg(const DiskChart& ch, const UV& uv) {
  const auto& p = ch.positions();
  double sum = 0;
  for (const Tri& t : ch.triangles())
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3], d = t[(c + 2) % 3];
      const double e = (angle2(uv[a], uv[b], uv[d]) - angle3(p[a], p[b], p[d])) * 180 / kPi;
      sum += e * e;
    }
  return std::sqrt(sum / (3.0 * ch.face_count()));
}

uint32_t flipped(const DiskChart& ch, const UV& uv) {
  uint32_t n = 0;
  for (const Tri& t : ch.triangles()) n += orient2d(uv[t[0]], uv[t[1]], uv[t[2]]) <= 0;
  return n;
}

bool all_finite(const UV& uv) {
  for (const Vec2d& q : uv)
    if (!std::isfinite(q.x) || !std::isfinite(q.y)) return false;
  return true;
}

// Largest distance between uv and the best rigid motion (rotation + translation, no reflection)
// of the points `ref` (2D Procrustes).
double rigid_misfit(const UV& uv, const std::vector<Vec2d>& ref) {
  const size_t n = uv.size();
  Vec2d cu{0, 0}, cr{0, 0};
  for (size_t i = 0; i < n; ++i) cu = cu + uv[i], cr = cr + ref[i];
  cu = cu * (1.0 / n), cr = cr * (1.0 / n);
  double sxx = 0, sxy = 0;  // sum of dot and cross of centred (ref, uv) pairs
  for (size_t i = 0; i < n; ++i) {
    const Vec2d a = ref[i] - cr, b = uv[i] - cu;
    sxx += a.x * b.x + a.y * b.y;
    sxy += cross(a, b);
  }
  const double th = std::atan2(sxy, sxx), c = std::cos(th), s = std::sin(th);
  double worst = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec2d a = ref[i] - cr;
    const Vec2d fit = Vec2d{c * a.x - s * a.y, s * a.x + c * a.y} + cu;
    worst = std::max(worst, std::hypot(fit.x - uv[i].x, fit.y - uv[i].y));
  }
  return worst;
}

// Best of `runs` wall-clock times of f(), in seconds (the machine is shared: the minimum is the
// least noisy estimate).
template <typename F>
double seconds(F&& f, int runs = 1) {
  double best = 1e300;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

TEST(Abf, FlatChartGivesItsOwnAnglesAndAnIsometry) {
  const Mesh m = grid_mesh(14, 11, 0.35, 7, tilted_plane);
  const DiskChart ch = chart_of(m);
  // In-plane coordinates of the (float-rounded) positions: the reference isometric layout.
  const Vec3d o = tilted_plane(0, 0), e1 = tilted_plane(1, 0) - o, e2 = tilted_plane(0, 1) - o;
  std::vector<Vec2d> ref;
  for (const Vec3d& p : ch.positions()) ref.push_back({dot(p - o, e1), dot(p - o, e2)});

  const AngleSolution s = abf_angles(ch, 0);
  ASSERT_EQ(s.angles.size(), 3u * ch.face_count());
  EXPECT_TRUE(s.converged);
  EXPECT_LE(s.iterations, 1u);
  const std::vector<double> a3 = corner_angles(ch);
  for (size_t k = 0; k < a3.size(); ++k) ASSERT_NEAR(s.angles[k], a3[k], 1e-6) << "corner " << k;

  for (const UV& uv : {abf(ch, 0), linear_abf(ch)}) {
    ASSERT_EQ(uv.size(), ch.vertex_count());
    EXPECT_LT(rigid_misfit(uv, ref), 1e-6);
    EXPECT_LT(angle_rms_deg(ch, uv), 1e-4);
    EXPECT_EQ(flipped(ch, uv), 0u);
  }
}

TEST(Abf, CapAnglesSatisfyTheFlatnessConstraints) {
  const Mesh m = cap_mesh(10, 0.9, 3);
  const DiskChart ch = chart_of(m);
  const AngleSolution s = abf_angles(ch, 0);
  ASSERT_EQ(s.angles.size(), 3u * ch.face_count());
  EXPECT_TRUE(s.converged);
  EXPECT_GE(s.iterations, 2u);  // the cap is not flat: Newton must actually work
  const auto& a = s.angles;
  for (uint32_t f = 0; f < ch.face_count(); ++f) ASSERT_NEAR(a[3 * f] + a[3 * f + 1] + a[3 * f + 2], kPi, 1e-8);
  uint32_t interior = 0;
  for (uint32_t v = 0; v < ch.vertex_count(); ++v) {
    if (ch.on_boundary(v)) continue;
    ++interior;
    double sum = 0, wheel = 0;
    for (uint32_t i = ch.vertex_face_offsets()[v]; i < ch.vertex_face_offsets()[v + 1]; ++i) {
      const uint32_t f = ch.vertex_faces()[i];
      const Tri& t = ch.triangles()[f];
      const int c = t[0] == v ? 0 : t[1] == v ? 1 : 2;
      sum += a[3 * f + c];
      wheel += std::log(std::sin(a[3 * f + (c + 1) % 3])) - std::log(std::sin(a[3 * f + (c + 2) % 3]));
    }
    ASSERT_NEAR(sum, 2 * kPi, 1e-8) << "vertex " << v;
    ASSERT_NEAR(wheel, 0, 1e-8) << "vertex " << v;
  }
  EXPECT_GT(interior, 200u);
  // The 3D angles break the vertex constraint by the cap's curvature: the test above has teeth.
  const std::vector<double> a3 = corner_angles(ch);
  double worst = 0;
  for (uint32_t v = 0; v < ch.vertex_count(); ++v) {
    if (ch.on_boundary(v)) continue;
    double sum = 0;
    for (uint32_t i = ch.vertex_face_offsets()[v]; i < ch.vertex_face_offsets()[v + 1]; ++i) {
      const uint32_t f = ch.vertex_faces()[i];
      const Tri& t = ch.triangles()[f];
      sum += a3[3 * f + (t[0] == v ? 0 : t[1] == v ? 1 : 2)];
    }
    worst = std::max(worst, std::abs(sum - 2 * kPi));
  }
  EXPECT_GT(worst, 1e-3);

  const UV uv = abf(ch, 0);
  ASSERT_EQ(uv.size(), ch.vertex_count());
  EXPECT_EQ(flipped(ch, uv), 0u);
  // Angles satisfying the constraints are reproduced by the reconstruction.
  std::vector<double> uv_angles;
  double worst_uv = 0;
  for (uint32_t f = 0; f < ch.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Tri& t = ch.triangles()[f];
      worst_uv = std::max(worst_uv, std::abs(angle2(uv[t[c]], uv[t[(c + 1) % 3]], uv[t[(c + 2) % 3]]) - a[3 * f + c]));
    }
  EXPECT_LT(worst_uv, 1e-6);
}

// RMS over all corners of (UV angle - 3D angle) / 3D angle: the error ABF's energy weighs.
double relative_angle_rms(const DiskChart& ch, const UV& uv) {
  const auto& p = ch.positions();
  double sum = 0;
  for (const Tri& t : ch.triangles())
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3], d = t[(c + 2) % 3];
      const double b3 = angle3(p[a], p[b], p[d]);
      const double e = (angle2(uv[a], uv[b], uv[d]) - b3) / b3;
      sum += e * e;
    }
  return std::sqrt(sum / (3.0 * ch.face_count()));
}

// On curved charts ABF's angles beat LSCM's, in degrees and relatively; linear ABF also beats
// LSCM and stays within 3% of ABF. It is not reliably between the two: it minimizes the error to
// the 3D angles themselves (what these metrics measure), ABF to the 3D angles scaled to 2 pi
// per vertex, so linear ABF is sometimes slightly lower. The strongly jittered cylinder has slivers, where ABF's 1/b^2
// weights trade large-angle accuracy for small-angle accuracy: LSCM wins there in degrees
// (0.063 vs 0.064), so only the relative error is asserted for it.
TEST(Abf, LessAngleDistortionThanLscmOnCurvedCharts) {
  struct Case {
    const char* name;
    Mesh mesh;
    bool degrees;  // assert the degree RMS too
  };
  const Case cases[] = {
      {"cap", cap_mesh(10, 0.9, 3), true},
      {"cylinder", grid_mesh(24, 14, 0.15, 11, cylinder), true},
      {"cylinder-slivers", grid_mesh(24, 14, 0.35, 11, cylinder), false},
      {"saddle", grid_mesh(20, 20, 0.35, 5, saddle), true},
  };
  for (const Case& c : cases) {
    const DiskChart ch = chart_of(c.mesh);
    const UV u_abf = abf(ch, 0), u_lin = linear_abf(ch), u_lscm = lscm(ch);
    ASSERT_EQ(u_abf.size(), ch.vertex_count());
    ASSERT_EQ(u_lin.size(), ch.vertex_count());
    ASSERT_EQ(u_lscm.size(), ch.vertex_count());
    const double r_abf = angle_rms_deg(ch, u_abf), r_lin = angle_rms_deg(ch, u_lin), r_lscm = angle_rms_deg(ch, u_lscm);
    const double q_abf = relative_angle_rms(ch, u_abf), q_lin = relative_angle_rms(ch, u_lin),
                 q_lscm = relative_angle_rms(ch, u_lscm);
    const AngleSolution s = abf_angles(ch, 0);
    std::printf("[ angles ] %-16s %4u faces: angle RMS deg abf %.4f (%u Newton steps, residual %.1e), linear abf %.4f, "
                "lscm %.4f; relative abf %.5f linear %.5f lscm %.5f\n",
                c.name, ch.face_count(), r_abf, s.iterations, s.residual, r_lin, r_lscm, q_abf, q_lin, q_lscm);
    EXPECT_LT(q_abf, q_lscm) << c.name;
    EXPECT_LT(q_lin, q_lscm) << c.name;
    EXPECT_NEAR(q_lin, q_abf, 0.03 * q_abf) << c.name;
    if (c.degrees) {
      EXPECT_LT(r_abf, r_lscm) << c.name;
      EXPECT_LT(r_lin, r_lscm) << c.name;
      EXPECT_NEAR(r_lin, r_abf, 0.03 * r_abf) << c.name;
    }
    EXPECT_EQ(flipped(ch, u_abf), 0u) << c.name;
  }
}

TEST(Abf, SliverTriangleStaysFinite) {
  Mesh m = grid_mesh(9, 9, 0.0, 1, saddle);
  // Pull the middle vertex of the first face around it almost onto that face's opposite edge:
  // the face becomes a sliver with angles near 0, 0 and pi.
  const uint32_t v = 4 * 9 + 4;
  uint32_t f = 0;
  while (m.triangles[f][0] != v && m.triangles[f][1] != v && m.triangles[f][2] != v) ++f;
  const Tri& t = m.triangles[f];
  const int c = t[0] == v ? 0 : t[1] == v ? 1 : 2;
  const Vec3f p = m.positions[v], b = m.positions[t[(c + 1) % 3]], d = m.positions[t[(c + 2) % 3]];
  const Vec3f mid{0.5f * (b.x + d.x), 0.5f * (b.y + d.y), 0.5f * (b.z + d.z)};
  m.positions[v] = {mid.x + 1e-4f * (p.x - mid.x), mid.y + 1e-4f * (p.y - mid.y), mid.z + 1e-4f * (p.z - mid.z)};
  const DiskChart ch = chart_of(m);
  const std::vector<double> a3 = corner_angles(ch);
  EXPECT_LT(*std::min_element(a3.begin(), a3.end()), 1e-3);  // a sliver below ABF's target clamp
  EXPECT_GT(*std::max_element(a3.begin(), a3.end()), kPi - 1e-3);
  for (const UV& uv : {abf(ch, 0), linear_abf(ch)}) {
    ASSERT_EQ(uv.size(), ch.vertex_count());
    EXPECT_TRUE(all_finite(uv));
  }
  const AngleSolution s = abf_angles(ch, 0);
  ASSERT_FALSE(s.angles.empty());
  for (double x : s.angles) ASSERT_TRUE(std::isfinite(x));
}

TEST(Abf, FlattenDispatchesBothMethods) {
  const DiskChart ch = chart_of(cap_mesh(5, 0.7, 9));
  FlattenOptions o;
  o.method = FlattenMethod::abf;
  const UV a = flatten(ch, o), b = abf(ch, 0);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
  o.method = FlattenMethod::linear_abf;
  const UV c = flatten(ch, o), d = linear_abf(ch);
  ASSERT_EQ(c.size(), d.size());
  for (size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c[i], d[i]);
  // One Newton step is not ABF's answer on a curved chart.
  double diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff = std::max(diff, std::hypot(a[i].x - c[i].x, a[i].y - c[i].y));
  EXPECT_GT(diff, 1e-6);
}

TEST(Abf, Timing) {
  for (uint32_t n : {23u, 51u, 159u}) {  // about 1k, 5k and 50k triangles
    const DiskChart ch = chart_of(grid_mesh(n, n, 0.35, 2, saddle));
    UV uv;
    AngleSolution s;
    const int runs = n < 100 ? 20 : 1;
    const double t_angles = seconds([&] { s = abf_angles(ch, 0); }, runs);
    const double t_abf = seconds([&] { uv = abf(ch, 0); }, runs);
    const double t_lin = seconds([&] { uv = linear_abf(ch); }, runs);
    const double t_lscm = seconds([&] { uv = lscm(ch); }, runs);
    std::printf("[ timing ] saddle %6u faces: abf %.2f ms (angles %.2f ms, %u Newton steps, %u factorizations, "
                "residual %.1e), linear abf %.2f ms, lscm %.2f ms\n",
                ch.face_count(), 1e3 * t_abf, 1e3 * t_angles, s.iterations, s.factorizations, s.residual, 1e3 * t_lin,
                1e3 * t_lscm);
    EXPECT_TRUE(s.converged);
    EXPECT_EQ(uv.size(), ch.vertex_count());
  }
}

}  // namespace
}  // namespace texforge::unwrap_impl
