// unwrap(): the contract on good and bad input (zero flips, zero overlaps, no mirrored charts,
// finite UVs inside the unit square), segments and seams as chart sources, determinism, and the
// real meshes of ../shared/data against the quality goals.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>

#include "io/io.hpp"
#include "test_util.hpp"
#include "topology/topology.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {
namespace {

// Every face has UVs, all finite and inside [0,1]^2; measure_distortion finds no flip, no mirrored
// chart and no overlap.
void expect_valid_atlas(const Mesh& m, const UnwrapReport& r, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(m.uv.index.size(), m.triangles.size());
  for (const Vec2f& p : m.uv.values) {
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y));
    EXPECT_GE(p.x, 0.f);
    EXPECT_LE(p.x, 1.f);
    EXPECT_GE(p.y, 0.f);
    EXPECT_LE(p.y, 1.f);
  }
  const DistortionReport d = measure_distortion(m, 1024);
  EXPECT_EQ(d.mesh.flipped, 0u);
  EXPECT_EQ(d.mesh.mirrored_faces, 0u);
  EXPECT_EQ(d.overlap_texels, 0u);
  EXPECT_TRUE(d.uv_in_unit_square);
  EXPECT_GE(r.charts, 1u);
}

Mesh grid(int n, double bend) {  // n x n quads on a cylinder-ish bent sheet
  Mesh m;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) {
      const double a = bend * (double(x) / n - 0.5);
      m.positions.push_back({float(bend > 0 ? std::sin(a) / bend : double(x) / n - 0.5),
                             float(double(y) / n), float(bend > 0 ? (1 - std::cos(a)) / bend : 0)});
    }
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const uint32_t i = uint32_t(y * (n + 1) + x);
      m.triangles.push_back({i, i + 1, i + uint32_t(n) + 2});
      m.triangles.push_back({i, i + uint32_t(n) + 2, i + uint32_t(n) + 1});
    }
  return m;
}

// Closed surface of a set of unit voxels (faces between filled and empty cells), welded.
Mesh voxel_surface(const std::vector<std::array<int, 3>>& cells) {
  std::map<std::array<int, 3>, int> filled;
  for (const auto& c : cells) filled[c] = 1;
  Mesh m;
  std::map<std::array<int, 3>, uint32_t> index;
  auto vertex = [&](int x, int y, int z) {
    auto [it, fresh] = index.emplace(std::array<int, 3>{x, y, z}, uint32_t(m.positions.size()));
    if (fresh) m.positions.push_back({float(x), float(y), float(z)});
    return it->second;
  };
  for (const auto& c : cells) {
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        std::array<int, 3> n = c;
        n[axis] += side ? 1 : -1;
        if (filled.count(n)) continue;
        // Quad on the face, counter-clockwise seen from outside.
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::array<int, 3> p[4];
        for (int k = 0; k < 4; ++k) {
          p[k] = c;
          p[k][axis] += side;
          p[k][u] += (k == 1 || k == 2);
          p[k][v] += (k >= 2);
        }
        uint32_t q[4];
        for (int k = 0; k < 4; ++k) q[k] = vertex(p[k][0], p[k][1], p[k][2]);
        if (side) {
          m.triangles.push_back({q[0], q[1], q[2]});
          m.triangles.push_back({q[0], q[2], q[3]});
        } else {
          m.triangles.push_back({q[0], q[2], q[1]});
          m.triangles.push_back({q[0], q[3], q[2]});
        }
      }
  }
  return m;
}

TEST(Unwrap, CubeIsValidAndMeasured) {
  Mesh m = test::cube();
  const UnwrapReport r = unwrap(m);
  expect_valid_atlas(m, r, "cube");
  const DistortionReport d = measure_distortion(m);
  EXPECT_LT(d.mesh.angle_rms_deg, 1e-3);  // a cube unfolds without distortion
  EXPECT_NEAR(d.mesh.l2_stretch, 1.0, 1e-4);
  EXPECT_GT(d.utilization, 0.3);
  ASSERT_EQ(m.face_chart.size(), m.triangles.size());
}

TEST(Unwrap, FlatSheetIsOneChartWithoutDistortion) {
  Mesh m = grid(20, 0);
  const UnwrapReport r = unwrap(m);
  expect_valid_atlas(m, r, "sheet");
  EXPECT_EQ(r.charts, 1u);
  const DistortionReport d = measure_distortion(m);
  EXPECT_LT(d.mesh.angle_rms_deg, 1e-3);
}

TEST(Unwrap, EmptyMeshIsAnError) {
  Mesh m;
  m.positions.push_back({0, 0, 0});
  EXPECT_NE(test::error_of([&] { unwrap(m); }).find("no triangles"), std::string::npos);
}

TEST(Unwrap, NonManifoldEdgesAndVertices) {
  Mesh m = grid(6, 0);
  // A fin on an interior edge (three faces on one edge) and a second sheet touching one vertex.
  const uint32_t a = 8, b = 9;  // edge of the grid's second row
  m.positions.push_back({0.f, 0.2f, 0.5f});
  m.triangles.push_back({a, b, uint32_t(m.positions.size() - 1)});
  const uint32_t base = uint32_t(m.positions.size());
  m.positions.push_back({0.6f, 1.2f, 0.3f});
  m.positions.push_back({0.9f, 1.1f, 0.4f});
  m.triangles.push_back({uint32_t(6 * 7 + 6), base, base + 1});  // shares only the far corner vertex
  const Topology topo = build_topology(m);
  ASSERT_FALSE(topo.nonmanifold_edges.empty());
  const UnwrapReport r = unwrap(m);
  expect_valid_atlas(m, r, "non-manifold");
}

TEST(Unwrap, DegenerateDuplicateAndIsolated) {
  Mesh m = grid(5, 1.0);
  const uint32_t n = uint32_t(m.positions.size());
  m.triangles.push_back({0, 0, 1});          // repeated index
  m.triangles.push_back({0, 1, 2});          // collinear: zero area
  m.triangles.push_back(m.triangles[3]);     // duplicate face
  m.positions.push_back({5.f, 5.f, 5.f});    // isolated vertex
  m.positions.push_back({m.positions[7]});   // a coincident copy, unreferenced
  (void)n;
  const UnwrapReport r = unwrap(m);
  expect_valid_atlas(m, r, "degenerate");
}

TEST(Unwrap, HugeAndTinyCoordinates) {
  for (double scale : {1e8, 1e-7}) {
    Mesh m = test::cube();
    for (Vec3f& p : m.positions) p = {float(p.x * scale + 3 * scale), float(p.y * scale), float(p.z * scale)};
    const UnwrapReport r = unwrap(m);
    expect_valid_atlas(m, r, "scaled cube");
  }
}

TEST(Unwrap, ThousandsOfTinyComponents) {
  Mesh m;
  for (int i = 0; i < 3000; ++i) {
    const uint32_t b = uint32_t(m.positions.size());
    const float x = float(i % 60), y = float(i / 60);
    m.positions.push_back({x, y, 0});
    m.positions.push_back({x + 0.3f, y, 0.1f});
    m.positions.push_back({x, y + 0.2f, 0.2f});
    m.triangles.push_back({b, b + 1, b + 2});
  }
  const UnwrapReport r = unwrap(m);
  expect_valid_atlas(m, r, "components");
  EXPECT_EQ(r.charts, 3000u);
}

TEST(Unwrap, ClosedGenusFiveSurface) {
  std::vector<std::array<int, 3>> cells;
  for (int x = 0; x < 11; ++x)
    for (int y = 0; y < 3; ++y)
      if (!(y == 1 && x % 2 == 1)) cells.push_back({x, y, 0});
  Mesh m = voxel_surface(cells);
  const auto stats = component_stats(build_topology(m));
  ASSERT_EQ(stats.size(), 1u);
  ASSERT_EQ(stats[0].genus, 5);
  ASSERT_TRUE(stats[0].closed);
  const UnwrapReport r = unwrap(m);
  expect_valid_atlas(m, r, "genus 5");
}

TEST(Unwrap, SegmentsStayTogether) {
  Mesh m = test::cube();
  m.segments = {{"bottom", -1}, {"top", -1}, {"sides", -1}};
  m.face_segment.resize(m.triangles.size());
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const double zsum = m.positions[m.triangles[f][0]].z + m.positions[m.triangles[f][1]].z + m.positions[m.triangles[f][2]].z;
    m.face_segment[f] = zsum == 0 ? 0 : (zsum == 3 ? 1 : 2);
  }
  UnwrapOptions o;
  o.charts.source = ChartOptions::Source::segments;
  const UnwrapReport r = unwrap(m, o);
  expect_valid_atlas(m, r, "segments");
  // No chart mixes segments.
  std::map<int32_t, int32_t> chart_segment;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    auto [it, fresh] = chart_segment.emplace(m.face_chart[f], m.face_segment[f]);
    EXPECT_EQ(it->second, m.face_segment[f]);
  }
}

TEST(Unwrap, SameResultWhateverTheThreadCount) {
  Mesh a = grid(30, 4.0), b = a;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    unwrap(a);
  }
  unwrap(b);
  ASSERT_EQ(a.uv.values.size(), b.uv.values.size());
  for (size_t i = 0; i < a.uv.values.size(); ++i) ASSERT_EQ(a.uv.values[i], b.uv.values[i]);
  EXPECT_EQ(a.uv.index, b.uv.index);
}

TEST(Unwrap, EveryMethodGivesAValidAtlas) {
  for (std::string_view name : flatten_method_names()) {
    Mesh m = grid(12, 2.0);
    UnwrapOptions o;
    o.flatten.method = *parse_flatten_method(name);
    if (o.flatten.method == FlattenMethod::perspective) o.flatten.eye = {0, 0.5, -3};
    const UnwrapReport r = unwrap(m, o);
    expect_valid_atlas(m, r, std::string(name).c_str());
  }
}

// The real meshes: zero flips/overlaps, angle RMS <= 1.5 degrees (the goal).
TEST(Unwrap, SharedMeshesMeetTheQualityGoals) {
  TEXFORGE_REQUIRE_SHARED(dir, "meshes");
  for (const char* rel : {"spot/spot_triangulated.obj", "fandisk/fandisk.obj", "rocker-arm/rocker-arm.off",
                          "bunny/stanford-bunny.obj", "camelhead/camelhead.off", "teapot/teapot.obj",
                          "elephant/elephant.off"}) {
    Mesh m = io::read_mesh(dir + "/" + rel);
    const UnwrapReport r = unwrap(m);
    expect_valid_atlas(m, r, rel);
    const DistortionReport d = measure_distortion(m);
    EXPECT_LE(d.mesh.angle_rms_deg, 1.5) << rel;
    EXPECT_LE(d.mesh.l2_stretch, 1.01) << rel;
  }
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

// A texel density too high for one atlas spills into more, each its own UDIM tile, no overlap.
TEST(Unwrap, SeveralAtlasesAreUdimTiles) {
  Mesh m;  // 40 separate unit right triangles
  for (int i = 0; i < 40; ++i) {
    const uint32_t b = uint32_t(m.positions.size());
    m.positions.push_back({float(2 * i), 0, 0});
    m.positions.push_back({float(2 * i + 1), 0, 0});
    m.positions.push_back({float(2 * i), 1, 0});
    m.triangles.push_back({b, b + 1, b + 2});
  }
  UnwrapOptions o;
  o.pack.resolution = 64;
  o.pack.texel_density = 20;  // each triangle about 20 texels wide: a 64^2 atlas holds a few
  o.pack.max_atlases = 12;
  const UnwrapReport r = unwrap(m, o);
  ASSERT_GT(r.atlases, 1u);
  ASSERT_EQ(r.chart_atlas.size(), r.charts);
  std::vector<int> faces_per_tile(r.atlases, 0);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const int tile = int(std::floor(m.uv.at(f, 0).x));
    ASSERT_GE(tile, 0);
    ASSERT_LT(tile, int(r.atlases));
    for (int c = 1; c < 3; ++c) EXPECT_EQ(int(std::floor(m.uv.at(f, c).x)), tile);
    ++faces_per_tile[size_t(tile)];
  }
  for (int n : faces_per_tile) EXPECT_GT(n, 0);
  const DistortionReport d = measure_distortion(m, 256);
  EXPECT_EQ(d.mesh.flipped, 0u);
  EXPECT_FALSE(d.uv_in_unit_square);
  // Too dense for the atlases allowed: a clear error.
  Mesh m2 = m;
  o.pack.max_atlases = 2;
  EXPECT_NE(test::error_of([&] { unwrap(m2, o); }).find("do not fit"), std::string::npos);
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

// A method that fails on a chart (perspective from an eye among the faces: points behind it give
// no projection) must not crash or leave a hole: the chart is repaired by LSCM.
TEST(Unwrap, FailedMethodIsRepaired) {
  Mesh m = grid(10, 3.0);
  UnwrapOptions o;
  o.flatten.method = FlattenMethod::perspective;
  o.flatten.eye = {0, 0.5, 0.2};
  const UnwrapReport r = unwrap(m, o);
  expect_valid_atlas(m, r, "perspective from inside");
  EXPECT_GT(r.repaired_charts, 0u);
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

// Several charts big enough for CHOLMOD (>= 4000 unknowns) flattened at once: the BLAS under it
// need not be thread-safe (serial OpenBLAS is not), so the result must not depend on threads.
TEST(Unwrap, LargeChartsAreThreadSafeAndDeterministic) {
  Mesh a;
  for (int k = 0; k < 4; ++k) {  // four separate bent sheets of 60 x 60 quads
    Mesh g = grid(60, 1.0 + 0.3 * k);
    const uint32_t base = uint32_t(a.positions.size());
    for (Vec3f p : g.positions) a.positions.push_back({p.x + 3.f * k, p.y, p.z});
    for (Tri t : g.triangles) a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  Mesh b = a;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    unwrap(a);
  }
  for (int run = 0; run < 2; ++run) {
    Mesh c = b;
    unwrap(c);
    ASSERT_EQ(a.uv.values.size(), c.uv.values.size());
    for (size_t i = 0; i < a.uv.values.size(); ++i) ASSERT_EQ(a.uv.values[i], c.uv.values[i]) << i;
  }
}

// One doubly curved cap of 20,808 faces: it cannot flatten within the stretch limit, so it is
// split with its halves flattened in parallel (charts of >= 20,000 faces); the atlas must not
// depend on the thread count.
TEST(Unwrap, ParallelSplitOfALargeChartIsDeterministic) {
  Mesh a = grid(102, 0);
  for (Vec3f& p : a.positions) {
    const float x = p.x, y = p.y - 0.5f;
    a.uv.values.push_back({x, y});
    p.z = 2.0f * (x * x + y * y);
  }
  a.uv.index = a.triangles;  // one UV chart without seams: the first chart is the whole cap
  UnwrapOptions o;
  o.charts.source = ChartOptions::Source::seams;
  Mesh b = a;
  UnwrapReport ra;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    ra = unwrap(a, o);
  }
  EXPECT_GT(ra.split_charts, 0u);
  const UnwrapReport rb = unwrap(b, o);
  EXPECT_EQ(ra.charts, rb.charts);
  ASSERT_EQ(a.uv.values.size(), b.uv.values.size());
  for (size_t i = 0; i < a.uv.values.size(); ++i) ASSERT_EQ(a.uv.values[i], b.uv.values[i]) << i;
}

}  // namespace
}  // namespace texforge
