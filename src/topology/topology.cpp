#include "topology/topology.hpp"

#include "core/error.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <functional>
#include <numeric>
#include <utility>
#include <unordered_map>

namespace texforge {
namespace {

// Union-find with path halving; small and allocation-free after construction.
struct DisjointSets {
  std::vector<uint32_t> parent;
  explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

inline uint32_t next_in_face(uint32_t h) { return h - h % 3 + (h + 1) % 3; }
inline uint32_t prev_in_face(uint32_t h) { return h - h % 3 + (h + 2) % 3; }

void build_edges(Topology& t, const std::vector<Tri>& tris) {
  // Half-edges grouped by their undirected key (a, b), a < b, in (a, b, half-edge) order:
  // deterministic ids without a hash map. A counting sort by a (buckets are vertex one-rings,
  // a few entries each) then a sort of each small bucket by (b, h) packed in one uint64: linear
  // and cache-friendly, where one indirect comparison sort of all 3F half-edges was ~5x slower.
  const size_t nh = tris.size() * 3;
  if (nh >= (size_t(1) << 31)) throw Error("mesh", "more than 715 million triangles: too many for the topology report");
  auto ends = [&](size_t h) {
    const uint32_t u = tris[h / 3][h % 3], v = tris[h / 3][(h + 1) % 3];
    return std::pair{std::min(u, v), std::max(u, v)};
  };
  std::vector<uint32_t> start(size_t(t.vertex_count) + 1, 0);
  for (size_t h = 0; h < nh; ++h) {
    const auto [a, b] = ends(h);
    if (a != b) ++start[a + 1];  // a half-edge between equal vertices (degenerate face) is no edge
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<uint64_t> bucket(start.back());  // (b << 32) | (h << 1) | direction, grouped by a
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t h = 0; h < nh; ++h) {
      const auto [a, b] = ends(h);
      // the half-edge's direction (a -> b or b -> a) in the lowest bit: a manifold edge's two
      // half-edges must run opposite ways, known here without reading the faces again
      if (a != b) bucket[fill[a]++] = (uint64_t(b) << 32) | (uint64_t(h) << 1) | (tris[h / 3][h % 3] != a);
    }
  }

  t.corner_edge.assign(nh, kNone);
  t.opposite.assign(nh, kNone);
  // Each vertex's bucket sorted and its edges counted in parallel (blocks of vertices), then ids
  // handed out in vertex order: the same edge ids as one sequential walk, for any thread count.
  const uint32_t nv = t.vertex_count, block = 4096;
  const uint32_t blocks = (nv + block - 1) / block;
  std::vector<uint32_t> first_edge(size_t(blocks) + 1, 0);
  auto each_block = [&](auto&& body) {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, blocks, 1), [&](const tbb::blocked_range<uint32_t>& r) {
      for (uint32_t k = r.begin(); k != r.end(); ++k) body(k, k * block, std::min(nv, (k + 1) * block));
    });
  };
  each_block([&](uint32_t k, uint32_t v0, uint32_t v1) {
    uint32_t n = 0;
    for (uint32_t a = v0; a < v1; ++a) {
      const auto first = bucket.begin() + start[a], last = bucket.begin() + start[a + 1];
      std::sort(first, last);
      for (auto i = first; i != last; ++i) n += i == first || (*i >> 32) != (*(i - 1) >> 32);
    }
    first_edge[k + 1] = n;
  });
  std::partial_sum(first_edge.begin(), first_edge.end(), first_edge.begin());
  t.edges.resize(first_edge.back());
  t.edge_faces.resize(first_edge.back());
  std::vector<std::vector<uint32_t>> misoriented(blocks), nonmanifold(blocks);
  each_block([&](uint32_t k, uint32_t v0, uint32_t v1) {
    uint32_t e = first_edge[k];
    for (uint32_t a = v0; a < v1; ++a) {
      const auto first = bucket.begin() + start[a], last = bucket.begin() + start[a + 1];
      for (auto i = first; i != last; ++e) {
        const uint32_t b = uint32_t(*i >> 32);
        auto j = i;
        while (j != last && uint32_t(*j >> 32) == b) ++j;
        t.edges[e] = {a, b};
        t.edge_faces[e] = uint32_t(j - i);
        for (auto q = i; q != j; ++q) t.corner_edge[uint32_t(*q) >> 1] = e;
        if (j - i == 2) {
          const uint32_t h0 = uint32_t(*i) >> 1, h1 = uint32_t(*(i + 1)) >> 1;
          if ((*i & 1) != (*(i + 1) & 1)) {
            t.opposite[h0] = h1;
            t.opposite[h1] = h0;
          } else {
            misoriented[k].push_back(e);
          }
        } else if (j - i > 2) {
          nonmanifold[k].push_back(e);
        }
        i = j;
      }
    }
  });
  for (uint32_t k = 0; k < blocks; ++k) {
    t.misoriented_edges.insert(t.misoriented_edges.end(), misoriented[k].begin(), misoriented[k].end());
    t.nonmanifold_edges.insert(t.nonmanifold_edges.end(), nonmanifold[k].begin(), nonmanifold[k].end());
  }
}

void build_vertex_faces(Topology& t, const std::vector<Tri>& tris) {
  t.vertex_face_offsets.assign(size_t(t.vertex_count) + 1, 0);
  for (const Tri& f : tris)
    for (int c = 0; c < 3; ++c)
      if (c == 0 || (f[c] != f[0] && (c == 1 || f[c] != f[1]))) ++t.vertex_face_offsets[f[c] + 1];
  std::partial_sum(t.vertex_face_offsets.begin(), t.vertex_face_offsets.end(), t.vertex_face_offsets.begin());
  t.vertex_faces.resize(t.vertex_face_offsets.back());
  std::vector<uint32_t> fill(t.vertex_face_offsets.begin(), t.vertex_face_offsets.end() - 1);
  for (uint32_t fi = 0; fi < tris.size(); ++fi) {
    const Tri& f = tris[fi];
    for (int c = 0; c < 3; ++c)
      if (c == 0 || (f[c] != f[0] && (c == 1 || f[c] != f[1]))) t.vertex_faces[fill[f[c]]++] = fi;
  }
}

void build_components(Topology& t, const std::vector<Tri>& tris) {
  DisjointSets sets(t.vertex_count);
  for (const Tri& f : tris) {
    sets.unite(f[0], f[1]);
    sets.unite(f[0], f[2]);
  }
  t.vertex_component.assign(t.vertex_count, kNone);
  std::vector<uint32_t> root_id(t.vertex_count, kNone);
  for (uint32_t v = 0; v < t.vertex_count; ++v) {
    if (t.vertex_face_offsets[v] == t.vertex_face_offsets[v + 1]) continue;  // unreferenced
    const uint32_t r = sets.find(v);
    if (root_id[r] == kNone) root_id[r] = t.component_count++;
    t.vertex_component[v] = root_id[r];
  }
  t.face_component.resize(tris.size());
  for (size_t f = 0; f < tris.size(); ++f) t.face_component[f] = t.vertex_component[tris[f][0]];
}

void build_nonmanifold_vertices(Topology& t, const std::vector<Tri>& tris) {
  // A vertex is manifold when its faces form one fan: connected through manifold edges at v.
  // One union-find over all corners (corner 3f+c is face f at vertex tris[f][c]), walked in
  // half-edge order: a manifold edge joins the corners of its two faces at each of its ends, and
  // the corners of one face at the same vertex (a degenerate face) are one. Each vertex then has
  // as many fans as distinct roots among its corners.
  const uint32_t nh = uint32_t(tris.size() * 3);
  DisjointSets corners(nh);
  for (uint32_t h = 0; h < nh; ++h) {
    const uint32_t f = h / 3;
    const Tri& tri = tris[f];
    const uint32_t c = h % 3, c1 = (c + 1) % 3;
    if (tri[c] == tri[c1]) corners.unite(h, 3 * f + c1);
    const uint32_t o = t.opposite[h];
    if (o == kNone || o < h) continue;
    // h runs tail -> head in f, o runs head -> tail in g: tail is o's end corner, head its start.
    corners.unite(h, next_in_face(o));
    corners.unite(next_in_face(h), o);
  }
  std::vector<uint8_t> fans(t.vertex_count, 0);
  for (uint32_t h = 0; h < nh; ++h)
    if (corners.find(h) == h) {
      uint8_t& n = fans[tris[h / 3][h % 3]];
      if (n < 2) ++n;
    }
  for (uint32_t v = 0; v < t.vertex_count; ++v)
    if (fans[v] > 1) t.nonmanifold_vertices.push_back(v);
}

void build_boundary_loops(Topology& t, const std::vector<Tri>& tris) {
  // Boundary edges have one face, hence one half-edge. A loop is walked as an undirected cycle:
  // on a non-orientable component (Moebius strip) the half-edges of one boundary curve do not
  // chain head to tail. The next edge at a vertex is found by rotating through the vertex's fan
  // (exact for manifold vertices); where the fan is broken (non-manifold or misoriented), any
  // unused boundary edge at that vertex continues the loop.
  const size_t nh = tris.size() * 3;
  auto is_boundary = [&](uint32_t h) {  // opposite first: it is read in order, edge_faces is not
    return t.opposite[h] == kNone && t.corner_edge[h] != kNone && t.edge_faces[t.corner_edge[h]] == 1;
  };
  auto tail = [&](uint32_t h) { return tris[h / 3][h % 3]; };
  auto head = [&](uint32_t h) { return tris[h / 3][(h % 3 + 1) % 3]; };
  std::unordered_multimap<uint32_t, uint32_t> at_vertex;  // vertex -> boundary half-edges touching it
  for (uint32_t h = 0; h < nh; ++h)
    if (is_boundary(h)) {
      at_vertex.emplace(tail(h), h);
      at_vertex.emplace(head(h), h);
    }
  std::vector<char> used(nh, 0);
  for (uint32_t start = 0; start < nh; ++start) {
    if (!is_boundary(start) || used[start]) continue;
    std::vector<uint32_t> loop;
    uint32_t h = start;
    bool forward = true;  // walking h from tail to head
    while (!used[h]) {
      used[h] = 1;
      loop.push_back(forward ? tail(h) : head(h));
      const uint32_t v = forward ? head(h) : tail(h);
      // Rotate around v inside the fan to the neighbouring boundary half-edge.
      uint32_t n = forward ? next_in_face(h) : prev_in_face(h);
      for (uint32_t guard = 0; guard < nh && n != kNone && !is_boundary(n); ++guard) {
        const uint32_t o = t.opposite[n];
        n = o == kNone ? kNone : (forward ? next_in_face(o) : prev_in_face(o));
      }
      bool next_forward = forward;
      if (n == kNone || (used[n] && n != start)) {
        n = kNone;
        const auto [lo, hi] = at_vertex.equal_range(v);
        for (auto it = lo; it != hi; ++it)
          if (!used[it->second] && (n == kNone || it->second < n)) n = it->second;
        if (n == kNone) break;  // an open chain (cannot happen on a valid mesh): stop here
        next_forward = tail(n) == v;
      }
      if (n == start) break;  // back where the loop began
      h = n;
      forward = next_forward;
    }
    t.boundary_loops.push_back(std::move(loop));
  }
}

}  // namespace

Topology build_topology(const std::vector<Tri>& tris, uint32_t vertex_count) {
  Topology t;
  t.vertex_count = vertex_count;
  t.face_count = uint32_t(tris.size());
  // Two independent halves at a time (each pass is bound by memory access, not arithmetic).
  tbb::parallel_invoke([&] { build_edges(t, tris); },
                       [&] {
                         build_vertex_faces(t, tris);
                         build_components(t, tris);
                       });
  tbb::parallel_invoke([&] { build_nonmanifold_vertices(t, tris); }, [&] { build_boundary_loops(t, tris); });
  return t;
}

std::vector<ComponentStats> component_stats(const Topology& t) {
  std::vector<ComponentStats> cs(t.component_count);
  for (uint32_t v = 0; v < t.vertex_count; ++v)
    if (t.vertex_component[v] != kNone) ++cs[t.vertex_component[v]].vertices;
  for (uint32_t f = 0; f < t.face_count; ++f) ++cs[t.face_component[f]].faces;
  for (uint32_t e = 0; e < t.edges.size(); ++e) {
    ComponentStats& c = cs[t.vertex_component[t.edges[e][0]]];
    ++c.edges;
    if (t.edge_faces[e] == 1) c.closed = false;
  }
  for (uint32_t e : t.nonmanifold_edges) cs[t.vertex_component[t.edges[e][0]]].manifold = false;
  for (uint32_t v : t.nonmanifold_vertices) cs[t.vertex_component[v]].manifold = false;
  for (const auto& loop : t.boundary_loops) ++cs[t.vertex_component[loop[0]]].boundary_loops;

  // Orientability: propagate a flip bit across manifold and misoriented edges; a contradiction
  // means no consistent orientation exists. Only misoriented edges ask for a flip, so a component
  // without one is orientable as it is (no flips at all satisfy every edge): the flood fill runs
  // only in components that hold a misoriented edge.
  std::vector<uint8_t> has_misoriented(t.component_count, 0);
  for (uint32_t e : t.misoriented_edges) has_misoriented[t.vertex_component[t.edges[e][0]]] = 1;
  std::vector<int8_t> flip(t.misoriented_edges.empty() ? 0 : t.face_count, -1);
  std::vector<uint32_t> stack;
  const size_t nh = size_t(t.face_count) * 3;
  // Misoriented edge -> its two half-edges (rare; only built when there are any).
  std::unordered_map<uint32_t, std::vector<uint32_t>> mis_half;
  for (uint32_t e : t.misoriented_edges) mis_half[e];
  if (!mis_half.empty())
    for (uint32_t h = 0; h < nh; ++h)
      if (auto it = mis_half.find(t.corner_edge[h]); it != mis_half.end()) it->second.push_back(h);
  for (uint32_t seed = 0; seed < flip.size(); ++seed) {
    if (flip[seed] >= 0 || !has_misoriented[t.face_component[seed]]) continue;
    flip[seed] = 0;
    stack.push_back(seed);
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      for (int c = 0; c < 3; ++c) {
        const uint32_t h = 3 * f + c;
        uint32_t g = kNone;
        int8_t want = flip[f];
        if (t.opposite[h] != kNone) {
          g = t.opposite[h] / 3;
        } else if (t.corner_edge[h] != kNone) {
          auto it = mis_half.find(t.corner_edge[h]);
          if (it == mis_half.end()) continue;
          for (uint32_t o : it->second)
            if (o != h) g = o / 3;
          want = int8_t(1 - want);
        }
        if (g == kNone || g == f) continue;
        if (flip[g] < 0) {
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want) {
          cs[t.face_component[f]].orientable = false;
        }
      }
    }
  }
  for (ComponentStats& c : cs) {
    c.euler = int64_t(c.vertices) - int64_t(c.edges) + int64_t(c.faces);
    if (!c.manifold) c.genus = -1;
    else if (c.orientable) c.genus = (2 - c.euler - int64_t(c.boundary_loops)) / 2;
    else c.genus = 2 - c.euler - int64_t(c.boundary_loops);
  }
  return cs;
}

std::vector<uint32_t> vertex_neighbors(const Topology& t, const std::vector<Tri>& tris, uint32_t v) {
  std::vector<uint32_t> out;
  for (uint32_t i = t.vertex_face_offsets[v]; i < t.vertex_face_offsets[v + 1]; ++i)
    for (uint32_t u : tris[t.vertex_faces[i]])
      if (u != v) out.push_back(u);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

uint32_t unreferenced_vertex_count(const Topology& t) {
  uint32_t n = 0;
  for (uint32_t v = 0; v < t.vertex_count; ++v) n += t.vertex_face_offsets[v] == t.vertex_face_offsets[v + 1];
  return n;
}

namespace {

// triangle_area(m, f) == 0, without the square root: the cross product of the edges (in double,
// exact enough that no non-zero product underflows) is the zero vector.
bool zero_area(const Mesh& m, const Tri& t) {
  const Vec3d a = to_double(m.positions[t[0]]);
  const Vec3d c = cross(to_double(m.positions[t[1]]) - a, to_double(m.positions[t[2]]) - a);
  return c.x == 0.0 && c.y == 0.0 && c.z == 0.0;
}

}  // namespace

FaceDefects face_defects(const Mesh& m) {
  // Duplicates: each face's sorted vertex triple (x, y, z), grouped by x with a counting sort,
  // then each small group sorted by (y, z): linear, where one sort of all triples is not.
  FaceDefects d;
  const size_t nv = m.positions.size();
  d.degenerate = uint32_t(tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, m.triangles.size(), 1 << 16), size_t(0),
      [&](const tbb::blocked_range<size_t>& r, size_t n) {
        for (size_t f = r.begin(); f != r.end(); ++f) {
          const Tri& t = m.triangles[f];
          n += t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || zero_area(m, t);
        }
        return n;
      },
      std::plus<>()));
  std::vector<uint32_t> start(nv + 1, 0);
  for (const Tri& t : m.triangles) ++start[std::min({t[0], t[1], t[2]}) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<uint64_t> rest(m.triangles.size());  // (y << 32) | z of each face, grouped by x
  for (const Tri& t : m.triangles) {
    Tri s = t;
    std::sort(s.begin(), s.end());
    rest[start[s[0]]++] = (uint64_t(s[1]) << 32) | s[2];
  }
  // start[x] is now the end of group x (and start[x - 1] its beginning).
  d.duplicate = uint32_t(tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, nv, 4096), size_t(0),
      [&](const tbb::blocked_range<size_t>& r, size_t n) {
        for (size_t x = r.begin(); x != r.end(); ++x) {
          const size_t begin = x == 0 ? 0 : start[x - 1], end = start[x];
          if (end - begin < 2) continue;
          std::sort(rest.begin() + begin, rest.begin() + end);
          for (size_t i = begin + 1; i < end; ++i) n += rest[i] == rest[i - 1];
        }
        return n;
      },
      std::plus<>()));
  return d;
}

uint32_t uv_chart_count(const Mesh& m, const Topology& t, std::vector<uint32_t>* face_chart) {
  if (m.uv.empty()) return 0;
  DisjointSets sets(m.triangles.size());
  const size_t nh = m.triangles.size() * 3;
  for (uint32_t h = 0; h < nh; ++h) {
    const uint32_t o = t.opposite[h];
    if (o == kNone || o < h) continue;
    // h goes a->b in face f, o goes b->a in face g: the UV values must agree at both ends.
    const uint32_t f = h / 3, g = o / 3;
    const Vec2f fa = m.uv.at(f, h % 3), fb = m.uv.at(f, (h + 1) % 3);
    const Vec2f gb = m.uv.at(g, o % 3), ga = m.uv.at(g, (o + 1) % 3);
    if (fa == ga && fb == gb) sets.unite(f, g);
  }
  std::vector<uint32_t> id(m.triangles.size(), kNone);
  uint32_t charts = 0;
  for (uint32_t f = 0; f < m.triangles.size(); ++f) {
    const uint32_t r = sets.find(f);
    if (id[r] == kNone) id[r] = charts++;
    if (face_chart) face_chart->push_back(id[r]);
  }
  return charts;
}

}  // namespace texforge
