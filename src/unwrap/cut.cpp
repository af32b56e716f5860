// Few, smooth cuts for segment parts (unwrap --charts segments): the shape of a part, shortest
// cut paths that open a cylinder-like part into a disk, and a split in two with a straightened
// border.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "unwrap/segment.hpp"

namespace texforge::unwrap_impl {
namespace {

uint32_t find(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// mesh face -> local index
std::unordered_map<uint32_t, uint32_t> local_index(std::span<const uint32_t> faces) {
  std::unordered_map<uint32_t, uint32_t> local;
  local.reserve(2 * faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i) local.emplace(faces[i], i);
  return local;
}

// Per local face and corner: the local neighbour across the edge, or kNone.
std::vector<std::array<uint32_t, 3>> local_adjacency(const Topology& topo, std::span<const uint32_t> faces,
                                                     const std::unordered_map<uint32_t, uint32_t>& local) {
  std::vector<std::array<uint32_t, 3>> adj(faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const uint32_t o = topo.opposite[3 * size_t(faces[i]) + c];
      auto it = o == kNone ? local.end() : local.find(o / 3);
      adj[i][c] = it == local.end() ? kNone : it->second;
    }
  return adj;
}

double edge_length(const Mesh& mesh, uint32_t f, int c) {
  const Tri& t = mesh.triangles[f];
  return length(to_double(mesh.positions[t[c]]) - to_double(mesh.positions[t[(c + 1) % 3]]));
}

// Edge-connected components of the faces with label l; returns the component id per face
// (kNone for other labels) and the component sizes.
uint32_t components(const std::vector<std::array<uint32_t, 3>>& adj, const std::vector<uint8_t>& label, uint8_t l,
                    std::vector<uint32_t>& comp, std::vector<uint32_t>& sizes) {
  const uint32_t n = uint32_t(adj.size());
  comp.assign(n, kNone);
  sizes.clear();
  std::vector<uint32_t> stack;
  for (uint32_t s = 0; s < n; ++s) {
    if (label[s] != l || comp[s] != kNone) continue;
    const uint32_t id = uint32_t(sizes.size());
    sizes.push_back(0);
    comp[s] = id;
    stack.push_back(s);
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      ++sizes[id];
      for (uint32_t g : adj[f])
        if (g != kNone && label[g] == l && comp[g] == kNone) comp[g] = id, stack.push_back(g);
    }
  }
  return uint32_t(sizes.size());
}

}  // namespace

PartShape part_shape(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces) {
  const auto local = local_index(faces);
  const auto adj = local_adjacency(topo, faces, local);
  std::unordered_map<uint32_t, uint32_t> vid;  // mesh vertex -> dense id
  for (uint32_t f : faces)
    for (uint32_t v : mesh.triangles[f]) vid.emplace(v, uint32_t(vid.size()));
  std::vector<uint32_t> parent(vid.size());
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<uint8_t> on_boundary(vid.size(), 0);
  int64_t edges = 0;
  for (uint32_t i = 0; i < faces.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const uint32_t g = adj[i][c];
      if (g != kNone) {
        edges += g > i;  // an interior edge counts once
        continue;
      }
      ++edges;
      const Tri& t = mesh.triangles[faces[i]];
      const uint32_t a = vid.at(t[c]), b = vid.at(t[(c + 1) % 3]);
      on_boundary[a] = on_boundary[b] = 1;
      const uint32_t ra = find(parent, a), rb = find(parent, b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  PartShape s;
  for (uint32_t v = 0; v < vid.size(); ++v) s.loops += on_boundary[v] && find(parent, v) == v;
  s.euler = int64_t(vid.size()) - edges + int64_t(faces.size());
  return s;
}

std::vector<uint32_t> loop_cuts(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces) {
  const auto local = local_index(faces);
  const auto adj = local_adjacency(topo, faces, local);
  std::unordered_map<uint32_t, uint32_t> vid;
  std::vector<uint32_t> mesh_vertex;
  for (uint32_t f : faces)
    for (uint32_t v : mesh.triangles[f])
      if (vid.emplace(v, uint32_t(vid.size())).second) mesh_vertex.push_back(v);
  const uint32_t nv = uint32_t(vid.size());
  std::vector<uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<uint8_t> on_boundary(nv, 0);
  struct Arc {
    uint32_t to, halfedge;
    double len;
  };
  std::vector<std::vector<Arc>> arcs(nv);
  for (uint32_t i = 0; i < faces.size(); ++i) {
    const Tri& t = mesh.triangles[faces[i]];
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = vid.at(t[c]), b = vid.at(t[(c + 1) % 3]);
      const uint32_t g = adj[i][c];
      if (g == kNone) {
        on_boundary[a] = on_boundary[b] = 1;
        const uint32_t ra = find(parent, a), rb = find(parent, b);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      } else if (g > i) {
        const uint32_t h = 3 * faces[i] + uint32_t(c);
        const double len = edge_length(mesh, faces[i], c);
        arcs[a].push_back({b, h, len});
        arcs[b].push_back({a, h, len});
      }
    }
  }
  std::vector<uint32_t> loop(nv, kNone);  // loop id of boundary vertices
  uint32_t loops = 0;
  {
    std::unordered_map<uint32_t, uint32_t> ids;
    for (uint32_t v = 0; v < nv; ++v)
      if (on_boundary[v]) {
        auto [it, fresh] = ids.emplace(find(parent, v), loops);
        loops += fresh;
        loop[v] = it->second;
      }
  }
  std::vector<uint32_t> cuts;
  if (loops < 2) return cuts;
  // Loop 0 (the one of the lowest vertex) starts the joined set; each round a multi-source
  // Dijkstra from everything joined so far stops at the first vertex of another loop.
  std::vector<uint8_t> joined_loop(loops, 0), source(nv, 0);
  joined_loop[0] = 1;
  std::vector<double> dist(nv);
  std::vector<uint32_t> pred(nv), pred_edge(nv);
  for (uint32_t round = 1; round < loops; ++round) {
    for (uint32_t v = 0; v < nv; ++v)
      if (loop[v] != kNone && joined_loop[loop[v]]) source[v] = 1;
    std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    for (uint32_t v = 0; v < nv; ++v)
      if (source[v]) dist[v] = 0, pred[v] = kNone, heap.push({0, v});
    uint32_t hit = kNone;
    while (!heap.empty()) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (d > dist[v]) continue;
      if (!source[v] && loop[v] != kNone) {  // a vertex of a loop not joined yet
        hit = v;
        break;
      }
      for (const Arc& e : arcs[v]) {
        const double nd = d + e.len;
        if (nd < dist[e.to]) dist[e.to] = nd, pred[e.to] = v, pred_edge[e.to] = e.halfedge, heap.push({nd, e.to});
      }
    }
    if (hit == kNone) return {};
    joined_loop[loop[hit]] = 1;
    for (uint32_t v = hit; !source[v]; v = pred[v]) {
      cuts.push_back(pred_edge[v]);
      if (v != hit) source[v] = 1;  // the path's vertices are boundary after the cut
    }
  }
  std::sort(cuts.begin(), cuts.end());
  return cuts;
}

double split_border_length(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces,
                           std::span<const uint8_t> label) {
  const auto local = local_index(faces);
  const auto adj = local_adjacency(topo, faces, local);
  double len = 0;
  for (uint32_t i = 0; i < faces.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const uint32_t g = adj[i][c];
      if (g != kNone && g > i && label[g] != label[i]) len += edge_length(mesh, faces[i], c);
    }
  return len;
}

std::array<std::vector<uint32_t>, 2> smooth_split(const Mesh& mesh, const Topology& topo, const FaceGeometry& geo,
                                                  std::span<const uint32_t> faces) {
  std::array<std::vector<uint32_t>, 2> halves = split_chart(topo, geo, faces);
  if (halves[0].empty() || halves[1].empty()) return halves;
  const uint32_t n = uint32_t(faces.size());
  const auto local = local_index(faces);
  const auto adj = local_adjacency(topo, faces, local);
  std::vector<uint8_t> label(n, 0);
  for (uint32_t f : halves[1]) label[local.at(f)] = 1;
  std::vector<std::array<double, 3>> len(n);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) len[i][c] = edge_length(mesh, faces[i], c);
  uint32_t count[2] = {uint32_t(halves[0].size()), uint32_t(halves[1].size())};
  std::vector<uint32_t> comp, sizes;
  // Every change shortens the border strictly, so this ends; the cap is a guard.
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool changed = false;
    for (uint32_t i = 0; i < n; ++i) {
      double same = 0, other = 0;
      for (int c = 0; c < 3; ++c) {
        const uint32_t g = adj[i][c];
        if (g == kNone) continue;
        (label[g] == label[i] ? same : other) += len[i][c];
      }
      if (other > same * (1 + 1e-9) && count[label[i]] > 1) {
        --count[label[i]];
        label[i] ^= 1;
        ++count[label[i]];
        changed = true;
      }
    }
    // Pieces cut off from a half (all but its largest component) join the other half.
    for (uint8_t l = 0; l < 2; ++l) {
      if (components(adj, label, l, comp, sizes) <= 1) continue;
      const uint32_t keep = uint32_t(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
      for (uint32_t i = 0; i < n; ++i)
        if (comp[i] != kNone && comp[i] != keep) label[i] ^= 1, --count[l], ++count[l ^ 1], changed = true;
    }
    if (!changed) break;
  }
  // The other half may have been split by the last joins; a final pass keeps both connected.
  for (uint8_t l = 0; l < 2; ++l) {
    if (components(adj, label, l, comp, sizes) <= 1) continue;
    const uint32_t keep = uint32_t(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    for (uint32_t i = 0; i < n; ++i)
      if (comp[i] != kNone && comp[i] != keep) label[i] ^= 1;
  }
  std::array<std::vector<uint32_t>, 2> out;
  for (uint32_t i = 0; i < n; ++i) out[label[i]].push_back(faces[i]);
  if (out[0].empty() || out[1].empty()) return halves;  // straightening swallowed a half: keep the split
  return out;
}

}  // namespace texforge::unwrap_impl
