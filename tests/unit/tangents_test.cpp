#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <numbers>
#include <set>

#include "core/core.hpp"
#include "core/tangents.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

constexpr double kPi = std::numbers::pi;

Vec3d xyz(Vec4f t) { return {t.x, t.y, t.z}; }
double angle_deg(Vec3d a, Vec3d b) {
  return std::atan2(length(cross(a, b)), dot(a, b)) * 180.0 / kPi;
}

// An n x n grid of quads (two triangles each) on the affine patch P(u,v) = o + u*A + v*B,
// u, v in [0,1], counter-clockwise seen from cross(A,B). Positions and uvs share one numbering.
Mesh patch(int n, Vec3f o, Vec3f a, Vec3f b) {
  Mesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const float u = float(i) / n, v = float(j) / n;
      m.positions.push_back(o + a * u + b * v);
      m.uv.values.push_back({u, v});
    }
  }
  auto id = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  m.uv.index = m.triangles;
  return m;
}

// A latitude-longitude sphere (radius 1): one position per pole and per ring vertex (the u seam
// shares positions), uvs with their own index (the seam duplicated), u east, v north.
Mesh uv_sphere(int rings, int segments) {
  Mesh m;
  m.positions.push_back({0, 0, 1});
  for (int i = 1; i < rings; ++i) {
    const double th = kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * kPi * j / segments;
      m.positions.push_back({float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th))});
    }
  }
  m.positions.push_back({0, 0, -1});
  const auto south = uint32_t(m.positions.size() - 1);
  auto pos = [&](int i, int j) -> uint32_t {
    if (i == 0) return 0;
    if (i == rings) return south;
    return uint32_t(1 + (i - 1) * segments + j % segments);
  };
  for (int i = 0; i <= rings; ++i) {
    for (int j = 0; j <= segments; ++j) m.uv.values.push_back({float(j) / segments, 1.f - float(i) / rings});
  }
  auto uv = [&](int i, int j) { return uint32_t(i * (segments + 1) + j); };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      // a (north, west), b (south, west), c (south, east), d (north, east)
      if (i + 1 < rings) {
        m.triangles.push_back({pos(i, j), pos(i + 1, j), pos(i + 1, j + 1)});
        m.uv.index.push_back({uv(i, j), uv(i + 1, j), uv(i + 1, j + 1)});
      }
      if (i > 0) {
        m.triangles.push_back({pos(i, j), pos(i + 1, j + 1), pos(i, j + 1)});
        m.uv.index.push_back({uv(i, j), uv(i + 1, j + 1), uv(i, j + 1)});
      }
    }
  }
  return m;
}

void expect_unit_finite_frames(const Mesh& m) {
  ASSERT_EQ(m.tangent.index.size(), m.triangles.size());
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_LT(m.tangent.index[f][c], m.tangent.values.size());
      const Vec4f t = m.tangent.at(f, c);
      ASSERT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z)) << "face " << f;
      EXPECT_NEAR(length(xyz(t)), 1.0, 1e-5) << "face " << f << " corner " << c;
      EXPECT_TRUE(t.w == 1.f || t.w == -1.f) << t.w;
      EXPECT_NEAR(dot(xyz(t), to_double(m.normal.at(f, c))), 0.0, 1e-5) << "face " << f << " corner " << c;
    }
  }
}

TEST(Normals, CubeCornersPointAlongTheDiagonals) {
  Mesh m = test::cube();
  compute_normals(m);
  ASSERT_EQ(m.normal.values.size(), 8u);
  EXPECT_EQ(m.normal.index, m.triangles);
  // Every cube vertex has three faces meeting at right angles, each covering 90 degrees of it
  // (two 45-degree triangle corners, or one 90-degree corner): the weights are equal.
  for (size_t v = 0; v < 8; ++v) {
    const Vec3d expected = normalized(to_double(m.positions[v]) - Vec3d{0.5, 0.5, 0.5});
    EXPECT_LT(angle_deg(to_double(m.normal.values[v]), expected), 1e-4) << "vertex " << v;
    EXPECT_NEAR(length(to_double(m.normal.values[v])), 1.0, 1e-6);
  }
}

TEST(Normals, SphereIsRadial) {
  Mesh m = uv_sphere(24, 48);
  compute_normals(m);
  ASSERT_EQ(m.normal.values.size(), m.positions.size());
  double worst = 0;
  for (size_t v = 0; v < m.positions.size(); ++v) {
    worst = std::max(worst, angle_deg(to_double(m.normal.values[v]), to_double(m.positions[v])));
  }
  EXPECT_LT(worst, 1.0);
}

TEST(Normals, UnusedAndDegenerateFallBack) {
  Mesh m = patch(1, {0, 0, 0}, {1, 0, 0}, {0, 1, 0});  // normal +z
  m.positions.push_back({5, 5, 5});                     // used by no face
  m.positions.push_back({1, 0, 0});                     // only in a zero-area face
  m.triangles.push_back({1, 5, 1});
  compute_normals(m);
  for (const Vec3f& n : m.normal.values) EXPECT_EQ(n, (Vec3f{0, 0, 1}));
  Mesh flat;
  flat.positions = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  flat.triangles = {{0, 1, 2}};
  compute_normals(flat);
  EXPECT_EQ(flat.normal.values[1], (Vec3f{0, 0, 1}));
}

TEST(Tangent, PlaneTangentIsDpDu) {
  // A skewed patch: dP/du = A is not perpendicular to dP/dv = B.
  const Vec3f a{2, 1, 0.5f}, b{-0.5f, 1.5f, 1};
  Mesh m = patch(4, {1, 2, 3}, a, b);
  compute_normals(m);
  compute_tangents(m);
  expect_unit_finite_frames(m);
  const Vec3d n = normalized(cross(to_double(a), to_double(b)));
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const Vec4f t = m.tangent.at(f, c);
      EXPECT_LT(angle_deg(xyz(t), to_double(a)), 1e-3);
      EXPECT_EQ(t.w, 1.f);
      // B = w * cross(N, T) is on the dP/dv side.
      EXPECT_GT(dot(cross(n, xyz(t)) * double(t.w), to_double(b)), 0.0);
    }
  }
  // Corners are shared per vertex: exactly one tangent value per position.
  EXPECT_EQ(m.tangent.values.size(), m.positions.size());
  std::map<uint32_t, uint32_t> id_of;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const auto [it, fresh] = id_of.emplace(m.triangles[f][c], m.tangent.index[f][c]);
      EXPECT_EQ(it->second, m.tangent.index[f][c]);
    }
  }
}

TEST(Tangent, ComparesValuesNotIndices) {
  // The same patch as a triangle soup: every corner has its own position, uv and normal index,
  // yet corners with equal values are one vertex and share a tangent.
  Mesh shared = patch(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  compute_normals(shared);
  Mesh soup;
  for (size_t f = 0; f < shared.triangles.size(); ++f) {
    Tri t;
    for (int c = 0; c < 3; ++c) {
      t[c] = uint32_t(soup.positions.size());
      soup.positions.push_back(shared.positions[shared.triangles[f][c]]);
      soup.uv.values.push_back(shared.uv.at(f, c));
      soup.normal.values.push_back(shared.normal.at(f, c));
    }
    soup.triangles.push_back(t);
  }
  soup.uv.index = soup.normal.index = soup.triangles;
  compute_tangents(shared);
  compute_tangents(soup);
  EXPECT_EQ(soup.tangent.values.size(), shared.positions.size());
  std::map<std::pair<float, float>, uint32_t> id_at;  // tangent index by (x, y) position
  for (size_t f = 0; f < soup.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const Vec3f p = soup.positions[soup.triangles[f][c]];
      const auto [it, fresh] = id_at.emplace(std::pair{p.x, p.y}, soup.tangent.index[f][c]);
      EXPECT_EQ(it->second, soup.tangent.index[f][c]);
      EXPECT_EQ(soup.tangent.at(f, c), shared.tangent.at(f, c));
    }
  }
}

// Two quads side by side sharing the edge x = 0, u = |x|: the left one is mirrored, and the seam
// vertices have equal uvs on both sides (so they weld into one vertex each).
Mesh mirrored_pair() {
  Mesh m;
  m.positions = {{-1, 0, 0}, {0, 0, 0}, {1, 0, 0}, {-1, 1, 0}, {0, 1, 0}, {1, 1, 0}};
  for (const Vec3f& p : m.positions) m.uv.values.push_back({std::fabs(p.x), p.y});
  m.triangles = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  m.uv.index = m.triangles;
  return m;
}

TEST(Tangent, MirroredIslandFlipsSignWithoutAveraging) {
  Mesh m = mirrored_pair();
  compute_normals(m);
  compute_tangents(m);
  expect_unit_finite_frames(m);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const bool left = f < 2;
    for (int c = 0; c < 3; ++c) {
      const Vec4f t = m.tangent.at(f, c);
      // dP/du is -x on the left, +x on the right, exactly: nothing is averaged over the seam.
      EXPECT_LT(angle_deg(xyz(t), {left ? -1.0 : 1.0, 0, 0}), 1e-5) << "face " << f << " corner " << c;
      EXPECT_EQ(t.w, left ? -1.f : 1.f);
      // The bitangent is dP/dv = +y on both sides.
      const Vec3d bt = cross(to_double(m.normal.at(f, c)), xyz(t)) * double(t.w);
      EXPECT_LT(angle_deg(bt, {0, 1, 0}), 1e-4);
    }
  }
  // The seam corners (positions 1 and 4) use different tangent values on the two sides.
  EXPECT_NE(m.tangent.index[0][1], m.tangent.index[2][0]);  // position 1
  EXPECT_NE(m.tangent.index[0][2], m.tangent.index[3][2]);  // position 4
  EXPECT_EQ(m.tangent.values.size(), 8u);  // 2 + 2 per side, 2 per side on the seam
}

TEST(Tangent, UvSeamSplitsButSmoothSurfaceAverages) {
  // A folded strip: two quads at 90 degrees with continuous uvs average across the fold; cutting
  // the uvs at the fold (same values on one side shifted) gives each side its own tangent.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}, {3, 4, 5}};
  // u along x everywhere, v across the fold
  m.uv.values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {1, 2}, {0, 2}};
  m.uv.index = m.triangles;
  compute_normals(m);
  compute_tangents(m);
  expect_unit_finite_frames(m);
  EXPECT_EQ(m.tangent.index[0][2], m.tangent.index[2][1]);  // position 2 shared across the fold
  for (const Vec4f& t : m.tangent.values) EXPECT_LT(angle_deg(xyz(t), {1, 0, 0}), 1e-4);
  // Cut: the second quad's uvs are an island of their own (shifted in u).
  Mesh cut = m;
  cut.uv.values.push_back({3, 1});
  cut.uv.values.push_back({4, 1});
  cut.uv.values.push_back({4, 2});
  cut.uv.values.push_back({3, 2});
  cut.uv.index[2] = {6, 7, 8};
  cut.uv.index[3] = {6, 8, 9};
  compute_tangents(cut);
  EXPECT_NE(cut.tangent.index[0][2], cut.tangent.index[2][1]);
}

TEST(Tangent, SphereTangentsFollowLongitude) {
  Mesh m = uv_sphere(32, 64);
  compute_normals(m);
  compute_tangents(m);
  expect_unit_finite_frames(m);
  // Interior vertices average the faces on both sides; on the u seam only one side counts, so
  // the tangent is a face chord there, half a segment (2.8 degrees) off the analytic direction.
  double worst = 0, worst_seam = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const Vec3d p = to_double(m.positions[m.triangles[f][c]]);
      if (std::fabs(p.z) > 0.999) continue;  // dP/du vanishes at the poles
      const Vec3d east = normalized(Vec3d{-p.y, p.x, 0});
      const Vec4f t = m.tangent.at(f, c);
      const bool seam = m.uv.at(f, c).x == 0.f || m.uv.at(f, c).x == 1.f;
      (seam ? worst_seam : worst) = std::max(seam ? worst_seam : worst, angle_deg(xyz(t), east));
      EXPECT_EQ(t.w, 1.f);
    }
  }
  EXPECT_LT(worst, 1.0);
  EXPECT_LT(worst_seam, 180.0 / 64 + 0.1);
  // The u seam splits tangents (the uvs differ there); both sides passed the check above.
  std::set<uint32_t> seam_ids;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (m.triangles[f][c] == 1 + 10 * 64) seam_ids.insert(m.tangent.index[f][c]);  // ring 11, u = 0 | 1
    }
  }
  EXPECT_EQ(seam_ids.size(), 2u);
}

TEST(Tangent, BusyVertexFan) {
  // 600 triangles around one centre (the large-bucket paths): planar uvs u = x, v = y; the two
  // halves of the fan carry different (tilted) normals at every corner, so the centre is two
  // vertices, each in one group of 300 faces.
  Mesh m;
  const int n = 600;
  m.positions.push_back({0, 0, 0});
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n;
    m.positions.push_back({float(std::cos(a)), float(std::sin(a)), 0.f});
  }
  for (const Vec3f& p : m.positions) m.uv.values.push_back({p.x, p.y});
  m.normal.values = {normalized(Vec3f{0, 0.2f, 1}), normalized(Vec3f{0, -0.2f, 1})};
  for (int k = 0; k < n; ++k) {
    m.triangles.push_back({0, uint32_t(1 + k), uint32_t(1 + (k + 1) % n)});
    const uint32_t half = k < n / 2 ? 0 : 1;
    m.normal.index.push_back({half, half, half});
  }
  m.uv.index = m.triangles;
  compute_tangents(m);
  expect_unit_finite_frames(m);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    EXPECT_EQ(m.tangent.index[f][0], m.tangent.index[f < n / 2 ? 0 : n - 1][0]);
    EXPECT_LT(angle_deg(xyz(m.tangent.at(f, 0)), {1, 0, 0}), 1e-3);  // x is in both normals' planes
  }
  EXPECT_NE(m.tangent.index[0][0], m.tangent.index[n - 1][0]);
}

TEST(Tangent, DegenerateUvsAndFacesStayFinite) {
  Mesh m = patch(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const uint32_t nuv = uint32_t(m.uv.values.size());
  m.uv.values.push_back({0.5f, 0.5f});
  m.uv.values.push_back({0.6f, 0.6f});
  m.uv.values.push_back({0.7f, 0.7f});
  m.uv.index[4] = {nuv, nuv, nuv};          // all three uvs equal
  m.uv.index[7] = {nuv, nuv + 1, nuv + 2};  // collinear uvs
  m.triangles.push_back({5, 5, 6});         // coincident positions
  m.uv.index.push_back({5, 5, 6});
  compute_normals(m);
  compute_tangents(m);
  expect_unit_finite_frames(m);
  // Faces away from the broken ones still get dP/du.
  EXPECT_LT(angle_deg(xyz(m.tangent.at(17, 0)), {1, 0, 0}), 1e-4);

  // Nothing usable at all: every uv the same, and a zero normal.
  Mesh flat = patch(2, {0, 0, 0}, {0, 0, 1}, {0, 1, 0});
  for (Vec2f& uv : flat.uv.values) uv = {0.25f, 0.25f};
  compute_normals(flat);
  compute_tangents(flat);
  expect_unit_finite_frames(flat);
  flat.normal.values[0] = {0, 0, 0};
  flat.uv.values[0] = {std::nanf(""), 0.f};
  compute_tangents(flat);
  for (const Vec4f& t : flat.tangent.values) {
    EXPECT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z));
    EXPECT_NEAR(length(xyz(t)), 1.0, 1e-5);
  }
}

// Blender 3.4's MikkTSpace (Mesh.calc_tangents) on spot decimated to 292 triangles, with the
// x < 0 half's uvs mirrored: made by
//   blender -b --factory-startup --python bench/blender_tangents.py --
//     ../shared/data/meshes/spot/spot_triangulated.obj OUT mirror decimate=0.05  (one line)
TEST(Tangent, MatchesBlenderMikkTSpace) {
  std::ifstream in(std::string(TEXFORGE_SOURCE_DIR) + "/tests/data/tangents/spot-decimated-mirrored.blender.txt");
  ASSERT_TRUE(in.good());
  Mesh m;
  std::vector<Vec4f> blender;
  std::vector<uint32_t> corner_vertex;
  std::string line, tag;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    s >> tag;
    if (tag == "v") {
      Vec3f p;
      s >> p.x >> p.y >> p.z;
      m.positions.push_back(p);
    } else if (tag == "c") {
      uint32_t v;
      Vec2f uv;
      Vec3f n;
      Vec4f t;
      s >> v >> uv.x >> uv.y >> n.x >> n.y >> n.z >> t.x >> t.y >> t.z >> t.w;
      corner_vertex.push_back(v);
      m.uv.values.push_back(uv);
      m.normal.values.push_back(n);
      blender.push_back(t);
    }
  }
  ASSERT_EQ(corner_vertex.size(), 3u * 292);
  for (uint32_t c = 0; c < corner_vertex.size(); c += 3) {
    m.triangles.push_back({corner_vertex[c], corner_vertex[c + 1], corner_vertex[c + 2]});
    m.uv.index.push_back({c, c + 1, c + 2});
  }
  m.normal.index = m.uv.index;
  ASSERT_NO_THROW(validate(m));
  compute_tangents(m);
  size_t mirrored = 0;
  std::map<uint32_t, Vec4f> blender_of;  // our tangent index -> Blender's value at its first corner
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const Vec4f ours = m.tangent.at(f, c), ref = blender[3 * f + c];
      EXPECT_LT(angle_deg(xyz(ours), xyz(ref)), 0.01) << "face " << f << " corner " << c;
      EXPECT_EQ(ours.w, ref.w) << "face " << f << " corner " << c;
      mirrored += ours.w < 0;
      // Corners that share one of our tangents got one tangent from Blender too.
      const auto [it, fresh] = blender_of.emplace(m.tangent.index[f][c], ref);
      EXPECT_LT(angle_deg(xyz(it->second), xyz(ref)), 1e-4);
    }
  }
  EXPECT_GT(mirrored, 300u);  // the mirrored half is really there
}

TEST(Tangent, RequiresUvAndNormals) {
  Mesh m = test::cube();
  EXPECT_NE(test::error_of([&] { compute_tangents(m); }).find("uv"), std::string::npos);
  compute_normals(m);
  EXPECT_NE(test::error_of([&] { compute_tangents(m); }).find("uv"), std::string::npos);
  Mesh p = patch(1, {0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  EXPECT_NE(test::error_of([&] { compute_tangents(p); }).find("normals"), std::string::npos);
  compute_normals(p);
  EXPECT_EQ(test::error_of([&] { compute_tangents(p); }), "no error");
}

}  // namespace
}  // namespace texforge
