// Adaptive subdivision (prepare/subdivide.cpp): crack-free (a closed two-manifold stays one),
// the face count a pass gives, the size bound reached, original vertices kept, attributes carried.
#include <gtest/gtest.h>

#include <cmath>

#include "prepare/prepare.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

double total_area(const Mesh& m) {
  double a = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) a += triangle_area(m, f);
  return a;
}
float area3(Vec3f a, Vec3f b, Vec3f c) { return 0.5f * length(cross(b - a, c - a)); }

TEST(Subdivide, OnePassSplitsEachMarkedEdgeOnBothSides) {
  const Mesh cube = test::cube();
  SubdivideOptions o;
  o.max_levels = 1;
  o.smooth = 0;
  SubdivideReport r;
  const Mesh m = subdivide_adaptive(cube, [](Vec3f, Vec3f, Vec3f) { return true; }, o, &r);
  // Every face marks its longest edge (the cube's 6 diagonals, each the longest of both its
  // faces): each split edge adds one vertex and one face on each of its two sides.
  EXPECT_EQ(r.passes, 1);
  EXPECT_EQ(m.positions.size(), 8u + 6u);
  EXPECT_EQ(m.triangles.size(), 12u + 2u * 6u);
  EXPECT_TRUE(is_closed_manifold(m));
  EXPECT_NEAR(total_area(m), 6.0, 1e-5);  // flat midpoints: the surface is unchanged
  for (size_t v = 0; v < 8; ++v) EXPECT_EQ(m.positions[v], cube.positions[v]);
}

TEST(Subdivide, AdaptiveRefinementIsCrackFreeAndReachesTheSizeBound) {
  // Refine only the faces with x > 0.3 until each is below 1/8 of its original area: a mix of
  // 1-, 2- and 3-edge patterns at the border of the refined region, where cracks would show as
  // boundary edges (a T-junction) in the manifold check.
  const Mesh s = test::icosphere(2);
  const float a0 = area3(s.positions[s.triangles[0][0]], s.positions[s.triangles[0][1]], s.positions[s.triangles[0][2]]);
  auto big = [&](Vec3f a, Vec3f b, Vec3f c) { return (a.x + b.x + c.x) / 3 > 0.3f && area3(a, b, c) > a0 / 8; };
  SubdivideOptions o;
  o.smooth = 0;
  SubdivideReport r;
  const Mesh m = subdivide_adaptive(s, big, o, &r);
  EXPECT_TRUE(is_closed_manifold(m));
  EXPECT_EQ(r.still_large, 0u);
  EXPECT_GE(r.passes, 3);
  EXPECT_GT(m.triangles.size(), s.triangles.size() * 3 / 2);
  EXPECT_NEAR(total_area(m), total_area(s), 1e-4 * total_area(s));
  // Faces away from the refined region are untouched (x < 0: not one face's vertex moved or added).
  size_t left = 0, left0 = 0;
  for (const Tri& t : s.triangles) left0 += s.positions[t[0]].x < -0.2f && s.positions[t[1]].x < -0.2f && s.positions[t[2]].x < -0.2f;
  for (const Tri& t : m.triangles) left += m.positions[t[0]].x < -0.2f && m.positions[t[1]].x < -0.2f && m.positions[t[2]].x < -0.2f;
  EXPECT_EQ(left, left0);
}

TEST(Subdivide, PhongMidpointsRoundACoarseSphereAndAttributesFollow) {
  Mesh s = test::icosphere(1);
  s.colors.assign(s.positions.size(), Vec4f{0.2f, 0.4f, 0.6f, 1.f});
  s.segments = {{"a", -1}, {"b", -1}};
  s.face_segment.resize(s.triangles.size());
  for (size_t f = 0; f < s.triangles.size(); ++f) s.face_segment[f] = int32_t(f % 2);
  s.uv.values = {{0, 0}, {1, 0}, {0, 1}};
  s.uv.index.assign(s.triangles.size(), Tri{0, 1, 2});
  SubdivideOptions o;
  o.max_levels = 3;
  auto all = [](Vec3f, Vec3f, Vec3f) { return true; };
  const Mesh flat = subdivide_adaptive(s, all, SubdivideOptions{3, 2'000'000, 0.f});
  const Mesh round = subdivide_adaptive(s, all, o);
  // (The face counts may differ: moved midpoints change which edge is a face's longest.)
  EXPECT_GT(round.triangles.size(), 4 * s.triangles.size());
  EXPECT_TRUE(is_closed_manifold(round));
  // Mean |radius - 1| over the new vertices: Phong midpoints lie nearer the sphere.
  auto off = [&](const Mesh& m) {
    double e = 0;
    for (size_t v = s.positions.size(); v < m.positions.size(); ++v) e += std::fabs(length(m.positions[v]) - 1.f);
    return e / double(m.positions.size() - s.positions.size());
  };
  EXPECT_LT(off(round), 0.5 * off(flat));
  ASSERT_EQ(round.colors.size(), round.positions.size());
  for (const Vec4f& c : round.colors) EXPECT_NEAR(c.y, 0.4f, 1e-6);
  ASSERT_EQ(round.face_segment.size(), round.triangles.size());
  ASSERT_EQ(round.uv.index.size(), round.triangles.size());
  validate(round, "round");
  // Children keep their parent's segment: both segments still hold about half the faces.
  size_t b = 0;
  for (int32_t x : round.face_segment) b += x == 1;
  EXPECT_GT(b, round.triangles.size() / 4);
  EXPECT_LT(b, round.triangles.size() * 3 / 4);
}

TEST(Subdivide, FaceLimitStopsBeforeThePassThatWouldPassIt) {
  const Mesh s = test::icosphere(1);
  SubdivideOptions o;
  o.max_faces = 200;
  SubdivideReport r;
  const Mesh m = subdivide_adaptive(s, [](Vec3f, Vec3f, Vec3f) { return true; }, o, &r);
  EXPECT_LE(m.triangles.size(), 200u);
  EXPECT_GT(r.still_large, 0u);
  EXPECT_TRUE(is_closed_manifold(m));
}

}  // namespace
}  // namespace texforge
