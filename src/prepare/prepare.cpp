// prepare: Taubin smoothing, small-component removal, meshoptimizer simplification (prepare.hpp).
#include "prepare/prepare.hpp"

#include <meshoptimizer.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "topology/topology.hpp"

namespace texforge {

namespace {

// One umbrella step: p += factor * (mean of neighbours - p), all vertices at once.
void laplacian_step(std::vector<Vec3f>& p, const std::vector<uint32_t>& offsets, const std::vector<uint32_t>& nbrs, double factor) {
  std::vector<Vec3f> next(p.size());
  tbb::parallel_for(size_t(0), p.size(), [&](size_t v) {
    const uint32_t b = offsets[v], e = offsets[v + 1];
    if (b == e) {
      next[v] = p[v];
      return;
    }
    Vec3d mean{};
    for (uint32_t k = b; k < e; ++k) mean = mean + to_double(p[nbrs[k]]);
    mean = mean * (1.0 / (e - b));
    const Vec3d q = to_double(p[v]) + (mean - to_double(p[v])) * factor;
    next[v] = {float(q.x), float(q.y), float(q.z)};
  });
  p.swap(next);
}

// Drops vertices no triangle uses, renumbering the triangles (positions and colours only).
void compact_vertices(Mesh& m) {
  std::vector<uint32_t> remap(m.positions.size(), kNone);
  std::vector<Vec3f> pos;
  std::vector<Vec4f> col;
  for (Tri& t : m.triangles)
    for (uint32_t& v : t) {
      if (remap[v] == kNone) {
        remap[v] = uint32_t(pos.size());
        pos.push_back(m.positions[v]);
        if (!m.colors.empty()) col.push_back(m.colors[v]);
      }
      v = remap[v];
    }
  m.positions.swap(pos);
  m.colors.swap(col);
}

void split_pinched_vertices(Mesh& m);

// Edge collapses that ignore the link condition leave two kinds of defect on a closed mesh:
// "fins", a face and its twin on the same three vertices (removed together, which makes their
// four-face edges manifold again), and pinched vertices where two fans of faces meet at one
// vertex (each extra fan gets its own copy of the vertex). A fin glued to the surface along one
// edge leaves a small hole when removed; loops of up to 8 edges are closed by a fan. Positions and triangles only.
void repair_collapse_defects(Mesh& m) {
  // Faces whose vertex set repeats: drop every copy.
  std::vector<uint32_t> order(m.triangles.size());
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](uint32_t f) {
    Tri t = m.triangles[f];
    std::sort(t.begin(), t.end());
    return t;
  };
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return std::pair(key(a), a) < std::pair(key(b), b); });
  std::vector<uint8_t> drop(m.triangles.size(), 0);
  for (size_t i = 0; i + 1 < order.size(); ++i)
    if (key(order[i]) == key(order[i + 1])) drop[order[i]] = drop[order[i + 1]] = 1;
  std::vector<Tri> kept;
  for (size_t f = 0; f < m.triangles.size(); ++f)
    if (!drop[f]) kept.push_back(m.triangles[f]);
  m.triangles.swap(kept);

  split_pinched_vertices(m);
  // A fin glued along one edge leaves a small hole where it is removed: close it with a fan.
  for (const std::vector<uint32_t>& loop : build_topology(m).boundary_loops)
    if (loop.size() >= 3 && loop.size() <= 8)
      for (size_t k = 1; k + 1 < loop.size(); ++k) m.triangles.push_back({loop[0], loop[k + 1], loop[k]});
  split_pinched_vertices(m);
}

// Each fan of faces around a vertex beyond the first gets its own copy of the vertex.
void split_pinched_vertices(Mesh& m) {
  // Fans: corners of one vertex joined across manifold edges (union-find over corners).
  const Topology topo = build_topology(m);
  std::vector<uint32_t> parent(m.triangles.size() * 3);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto unite = [&](uint32_t a, uint32_t b) { parent[find(a)] = find(b); };
  for (uint32_t h = 0; h < topo.opposite.size(); ++h) {
    const uint32_t o = topo.opposite[h];
    if (o == kNone || o < h) continue;
    const uint32_t f = h / 3, c = h % 3, g = o / 3, d = o % 3;
    unite(3 * f + c, 3 * g + (d + 1) % 3);  // both corners at the half-edge's start
    unite(3 * f + (c + 1) % 3, 3 * g + d);  // both corners at its end
  }
  std::vector<uint32_t> first_root(m.positions.size(), kNone);
  std::vector<std::pair<uint32_t, uint32_t>> copies;  // (root, new vertex)
  for (uint32_t corner = 0; corner < parent.size(); ++corner) {
    uint32_t& v = m.triangles[corner / 3][corner % 3];
    const uint32_t root = find(corner);
    if (first_root[v] == kNone || first_root[v] == root) {
      first_root[v] = root;
      continue;
    }
    auto it = std::find_if(copies.begin(), copies.end(), [&](const auto& p) { return p.first == root; });
    if (it == copies.end()) {
      copies.push_back({root, uint32_t(m.positions.size())});
      m.positions.push_back(m.positions[v]);
      if (!m.colors.empty()) m.colors.push_back(m.colors[v]);
      it = copies.end() - 1;
    }
    v = it->second;
  }
}

Mesh geometry_only(const Mesh& in) {
  Mesh m;
  m.positions = in.positions;
  m.triangles = in.triangles;
  m.colors = in.colors;
  return m;
}

}  // namespace

void taubin_smooth(Mesh& mesh, const SmoothOptions& o) {
  if (mesh.triangles.empty() || o.iterations <= 0) return;
  // One-ring neighbour lists (CSR) from the undirected edges.
  const Topology topo = build_topology(mesh);
  std::vector<uint32_t> offsets(mesh.positions.size() + 1, 0), nbrs(topo.edges.size() * 2);
  for (const auto& e : topo.edges) ++offsets[e[0] + 1], ++offsets[e[1] + 1];
  for (size_t v = 0; v < mesh.positions.size(); ++v) offsets[v + 1] += offsets[v];
  std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
  for (const auto& e : topo.edges) nbrs[fill[e[0]]++] = e[1], nbrs[fill[e[1]]++] = e[0];
  for (int it = 0; it < o.iterations; ++it) {
    laplacian_step(mesh.positions, offsets, nbrs, o.lambda);
    laplacian_step(mesh.positions, offsets, nbrs, o.mu);
  }
}

uint32_t remove_small_components(Mesh& mesh, double min_fraction) {
  if (mesh.triangles.empty()) return 0;
  const Topology topo = build_topology(mesh);
  if (topo.component_count <= 1) return 0;
  std::vector<uint32_t> faces(topo.component_count, 0);
  for (uint32_t c : topo.face_component) ++faces[c];
  const uint32_t largest = *std::max_element(faces.begin(), faces.end());
  Mesh out = geometry_only(mesh);
  out.triangles.clear();
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    if (faces[topo.face_component[f]] >= min_fraction * largest) out.triangles.push_back(mesh.triangles[f]);
  uint32_t removed = 0;
  for (uint32_t n : faces) removed += n < min_fraction * largest;
  compact_vertices(out);
  mesh = std::move(out);
  return removed;
}

bool is_closed_manifold(const Mesh& mesh) {
  for (const Tri& t : mesh.triangles)
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return false;
  const Topology topo = build_topology(mesh);
  if (!topo.boundary_loops.empty() || !topo.nonmanifold_edges.empty() || !topo.nonmanifold_vertices.empty() ||
      !topo.misoriented_edges.empty())
    return false;
  for (uint32_t h = 0; h < topo.opposite.size(); ++h)
    if (topo.opposite[h] == kNone) return false;
  return true;
}

Mesh simplify(const Mesh& mesh, const SimplifyOptions& o, SimplifyReport* report) {
  SimplifyReport r;
  r.faces_before = uint32_t(mesh.triangles.size());
  r.closed_manifold_before = is_closed_manifold(mesh);
  Mesh result = geometry_only(mesh);
  if (mesh.triangles.size() > o.target_faces) {
    const size_t n = mesh.triangles.size() * 3;
    std::vector<uint32_t> idx(n), dst(n);
    for (size_t f = 0; f < mesh.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c) idx[f * 3 + size_t(c)] = mesh.triangles[f][size_t(c)];
    // Budgets tried: the target, then a few slightly smaller ones (the result stays within the
    // budget), then larger ones.
    std::vector<double> budgets;
    for (int a = 0; a < std::max(1, o.attempts); ++a) budgets.push_back(o.target_faces * (1.0 - 0.04 * a));
    for (int a = 1; a <= std::max(1, o.attempts); ++a) budgets.push_back(o.target_faces * std::pow(1.15, a));
    for (const double target : budgets) {
      ++r.attempts;
      float err = 0;
      const size_t m = meshopt_simplify(dst.data(), idx.data(), n, &mesh.positions[0].x, mesh.positions.size(), sizeof(Vec3f),
                                        size_t(std::min<double>(target, mesh.triangles.size())) * 3, o.max_error, 0, &err);
      Mesh cand = geometry_only(mesh);
      cand.triangles.resize(m / 3);
      for (size_t f = 0; f < m / 3; ++f) cand.triangles[f] = {dst[f * 3], dst[f * 3 + 1], dst[f * 3 + 2]};
      compact_vertices(cand);
      repair_collapse_defects(cand);
      compact_vertices(cand);
      if (!r.closed_manifold_before || is_closed_manifold(cand)) {
        result = std::move(cand);
        r.error = err;
        r.simplified = true;
        break;
      }
    }
  }
  r.faces_after = uint32_t(result.triangles.size());
  r.closed_manifold_after = is_closed_manifold(result);
  if (report) *report = r;
  return result;
}

}  // namespace texforge
