#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "core/mesh.hpp"
#include "test_util.hpp"
#include "topology/topology.hpp"

namespace texforge {
namespace {

TEST(Topology, ClosedCubeIsGenusZero) {
  const Mesh m = test::cube();
  const Topology t = build_topology(m);
  EXPECT_EQ(t.edges.size(), 18u);
  EXPECT_EQ(t.component_count, 1u);
  EXPECT_TRUE(t.boundary_loops.empty());
  EXPECT_TRUE(t.nonmanifold_edges.empty());
  EXPECT_TRUE(t.nonmanifold_vertices.empty());
  EXPECT_TRUE(t.misoriented_edges.empty());
  const auto cs = component_stats(t);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].euler, 2);
  EXPECT_EQ(cs[0].genus, 0);
  EXPECT_TRUE(cs[0].closed && cs[0].manifold && cs[0].orientable);
  for (uint32_t h = 0; h < 36; ++h) ASSERT_NE(t.opposite[h], kNone);
  EXPECT_EQ(vertex_neighbors(t, m.triangles, 0).size(), 5u);  // cube corner 0 touches 5 others
}

TEST(Topology, OpenBoxHasOneBoundaryLoop) {
  Mesh m = test::cube();
  m.triangles.erase(m.triangles.begin() + 2, m.triangles.begin() + 4);  // remove the top
  const Topology t = build_topology(m);
  ASSERT_EQ(t.boundary_loops.size(), 1u);
  EXPECT_EQ(t.boundary_loops[0].size(), 4u);
  const auto cs = component_stats(t);
  EXPECT_EQ(cs[0].euler, 1);
  EXPECT_EQ(cs[0].genus, 0);
  EXPECT_FALSE(cs[0].closed);
}

TEST(Topology, TorusGridHasGenusOne) {
  // n x n grid with both directions wrapped: a torus.
  const uint32_t n = 6;
  Mesh m;
  for (uint32_t i = 0; i < n * n; ++i) m.positions.push_back({float(i % n), float(i / n), 0});
  auto id = [&](uint32_t i, uint32_t j) { return (j % n) * n + (i % n); };
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  const auto cs = component_stats(build_topology(m));
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].euler, 0);
  EXPECT_EQ(cs[0].genus, 1);
  EXPECT_TRUE(cs[0].orientable);
}

TEST(Topology, NonManifoldEdgeAndVertex) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {5, 5, 5}, {6, 5, 5}, {5, 6, 5}, {4, 4, 4}, {4, 5, 4}};
  // Three triangles on edge 0-1 (non-manifold edge).
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  // Bowtie: two triangles sharing only vertex 5.
  m.triangles.push_back({5, 6, 7});
  m.triangles.push_back({5, 8, 9});
  const Topology t = build_topology(m);
  EXPECT_EQ(t.nonmanifold_edges.size(), 1u);
  EXPECT_EQ(t.edges[t.nonmanifold_edges[0]], (std::array<uint32_t, 2>{0, 1}));
  EXPECT_EQ(t.component_count, 2u);
  const auto cs = component_stats(t);
  EXPECT_FALSE(cs[0].manifold);
  EXPECT_EQ(cs[0].genus, -1);
}

TEST(Topology, DegenerateFaces) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}, {0, 1, 2}, {3, 3, 1}};  // fine, zero area (collinear), repeated index
  EXPECT_EQ(face_defects(m).degenerate, 2u);
}

TEST(Topology, BowtieVertexIsNonManifold) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  const Topology t = build_topology(m);
  ASSERT_EQ(t.nonmanifold_vertices.size(), 1u);
  EXPECT_EQ(t.nonmanifold_vertices[0], 0u);
  EXPECT_EQ(t.component_count, 1u);
  EXPECT_EQ(t.boundary_loops.size(), 2u);
}

TEST(Topology, MisorientedFaceIsDetected) {
  Mesh m = test::cube();
  std::swap(m.triangles[0][1], m.triangles[0][2]);  // flip one face
  const Topology t = build_topology(m);
  EXPECT_EQ(t.misoriented_edges.size(), 3u);
  const auto cs = component_stats(t);
  EXPECT_TRUE(cs[0].orientable);  // the cube can still be oriented consistently
  EXPECT_TRUE(t.boundary_loops.empty());
}

TEST(Topology, MobiusStripIsNotOrientable) {
  // A strip of 5 quads whose ends are glued with a half twist.
  const uint32_t n = 5;
  Mesh m;
  for (uint32_t i = 0; i < n; ++i) {
    m.positions.push_back({float(i), 0, 0});
    m.positions.push_back({float(i), 1, 0});
  }
  auto top = [&](uint32_t i) { return 2 * (i % n) + 1; };
  auto bot = [&](uint32_t i) { return 2 * (i % n); };
  for (uint32_t i = 0; i + 1 < n; ++i) {
    m.triangles.push_back({bot(i), bot(i + 1), top(i + 1)});
    m.triangles.push_back({bot(i), top(i + 1), top(i)});
  }
  // Twisted closing quad: (bot n-1, top n-1) connects to (top 0, bot 0).
  m.triangles.push_back({bot(n - 1), top(0), bot(0)});
  m.triangles.push_back({bot(n - 1), bot(0), top(n - 1)});
  const auto cs = component_stats(build_topology(m));
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_FALSE(cs[0].orientable);
  EXPECT_EQ(cs[0].boundary_loops, 1u);  // a Moebius strip has a single boundary curve
  EXPECT_EQ(cs[0].euler, 0);
}

TEST(Topology, DuplicateFacesAndUnreferenced) {
  Mesh m = test::cube();
  m.positions.push_back({9, 9, 9});
  m.triangles.push_back({2, 1, 0});  // same vertex set as {0,2,1}
  const FaceDefects d = face_defects(m);
  EXPECT_EQ(d.duplicate, 1u);
  EXPECT_EQ(unreferenced_vertex_count(build_topology(m)), 1u);
}

TEST(Topology, UvChartsFollowSeams) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.uv.values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {5, 5}};
  m.uv.index = {{0, 1, 2}, {0, 2, 3}};
  EXPECT_EQ(uv_chart_count(m, build_topology(m)), 1u);
  m.uv.index[1] = {4, 2, 3};  // a seam along the shared edge 0-2
  EXPECT_EQ(uv_chart_count(m, build_topology(m)), 2u);
}

// The linear-time passes (counting-sorted edges, corner union-find for fans, grouped duplicate
// search) against the plain definitions, on random soups with degenerate, duplicate, misoriented
// and non-manifold faces.
TEST(Topology, MatchesTheDefinitionsOnRandomSoups) {
  std::mt19937 rng(7);
  for (int round = 0; round < 32; ++round) {
    Mesh m;
    // The last rounds are big soups (several of build_edges' parallel vertex blocks), their
    // faces drawn from small windows of vertices so that edges are shared.
    const bool big = round >= 30;
    const uint32_t nv = big ? 4500 + rng() % 2000 : 4 + rng() % 12;
    for (uint32_t v = 0; v < nv; ++v) m.positions.push_back({float(rng() % 5), float(rng() % 5), float(rng() % 5)});
    const uint32_t nf = big ? 2 * nv : 1 + rng() % 40;
    for (uint32_t f = 0; f < nf; ++f) {
      if (!big) {
        m.triangles.push_back({uint32_t(rng() % nv), uint32_t(rng() % nv), uint32_t(rng() % nv)});
        continue;
      }
      const uint32_t base = rng() % (nv - 4);
      m.triangles.push_back({base + uint32_t(rng() % 4), base + uint32_t(rng() % 4), base + uint32_t(rng() % 4)});
    }
    const Topology t = build_topology(m);

    // Edges: undirected pairs of distinct vertices, sorted, with their half-edges in order.
    std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> edges;
    for (uint32_t h = 0; h < 3 * nf; ++h) {
      const uint32_t u = m.triangles[h / 3][h % 3], v = m.triangles[h / 3][(h + 1) % 3];
      if (u != v) edges[{std::min(u, v), std::max(u, v)}].push_back(h);
    }
    ASSERT_EQ(t.edges.size(), edges.size());
    std::vector<uint32_t> opposite(3 * nf, kNone), nonmanifold, misoriented;
    uint32_t e = 0;
    for (const auto& [key, hs] : edges) {
      EXPECT_EQ(t.edges[e][0], key.first);
      EXPECT_EQ(t.edges[e][1], key.second);
      EXPECT_EQ(t.edge_faces[e], hs.size());
      for (uint32_t h : hs) EXPECT_EQ(t.corner_edge[h], e);
      if (hs.size() == 2) {
        if (m.triangles[hs[0] / 3][hs[0] % 3] != m.triangles[hs[1] / 3][hs[1] % 3]) {
          opposite[hs[0]] = hs[1];
          opposite[hs[1]] = hs[0];
        } else {
          misoriented.push_back(e);
        }
      } else if (hs.size() > 2) {
        nonmanifold.push_back(e);
      }
      ++e;
    }
    EXPECT_EQ(t.opposite, opposite);
    EXPECT_EQ(t.nonmanifold_edges, nonmanifold);
    EXPECT_EQ(t.misoriented_edges, misoriented);

    // Fans: faces at v joined through manifold edges incident to v, by a flood fill.
    std::vector<uint32_t> fan_vertices;
    std::vector<std::set<uint32_t>> faces_at(nv);
    for (uint32_t f = 0; f < nf; ++f)
      for (uint32_t u : m.triangles[f]) faces_at[u].insert(f);
    for (uint32_t v = 0; v < nv; ++v) {
      const std::vector<uint32_t> faces(faces_at[v].begin(), faces_at[v].end());
      if (faces.empty()) continue;
      std::set<uint32_t> seen{faces[0]};
      std::vector<uint32_t> stack{faces[0]};
      while (!stack.empty()) {
        const uint32_t f = stack.back();
        stack.pop_back();
        for (uint32_t c = 0; c < 3; ++c) {
          const uint32_t h = 3 * f + c;
          if (opposite[h] == kNone || (m.triangles[f][c] != v && m.triangles[f][(c + 1) % 3] != v)) continue;
          if (seen.insert(opposite[h] / 3).second) stack.push_back(opposite[h] / 3);
        }
      }
      if (seen.size() < faces.size()) fan_vertices.push_back(v);
    }
    EXPECT_EQ(t.nonmanifold_vertices, fan_vertices) << "round " << round;

    // Duplicates: faces whose vertex set an earlier face has.
    std::set<std::array<uint32_t, 3>> sets;
    uint32_t duplicates = 0;
    for (Tri tri : m.triangles) {
      std::sort(tri.begin(), tri.end());
      duplicates += !sets.insert(tri).second;
    }
    EXPECT_EQ(face_defects(m).duplicate, duplicates);
  }
}

}  // namespace
}  // namespace texforge
