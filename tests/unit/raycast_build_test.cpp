// RayCaster's two BVH builds (raycast/raycast.hpp): the fast (Morton) build the bake picks for
// highs with few rays per triangle must find the same hits as the SAH build.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "raycast/raycast.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

TEST(RayCasterBuild, FastBuildFindsTheSameHits) {
  const Mesh sphere = test::icosphere(4, 1.f);
  const RayCaster medium(sphere, RayCaster::Build::medium), fast(sphere, RayCaster::Build::fast);
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  std::vector<RayCaster::Ray> rays;
  for (int i = 0; i < 4000; ++i) {
    Vec3f d{g(rng), g(rng), g(rng)};
    d = d * (1.f / length(d));
    // From a point near the surface, outward and inward (the bake's two-sided search).
    const float r = 0.97f + 0.06f * float(i % 7) / 6.f;
    rays.push_back({d * r, i % 2 ? d : d * -1.f, 0.2f});
  }
  std::vector<RayCaster::Hit> a(rays.size()), b(rays.size());
  medium.intersect(rays.data(), a.data(), rays.size());
  fast.intersect(rays.data(), b.data(), rays.size());
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(a[i].valid(), b[i].valid()) << "ray " << i;
    if (!a[i].valid()) continue;
    ++hits;
    EXPECT_NEAR(a[i].t, b[i].t, 1e-6f) << "ray " << i;
    const RayCaster::Hit one = fast.intersect(rays[i].org, rays[i].dir, rays[i].tfar);  // the single-ray path
    EXPECT_EQ(one.prim, b[i].prim);
  }
  EXPECT_GT(hits, 1000);
}

}  // namespace
}  // namespace texforge
