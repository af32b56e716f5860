// Colours for faces no photo sees: the nearest seen colour along the surface (photo_impl.hpp).
#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <vector>

#include "photo/photo_impl.hpp"

namespace texforge::photo_impl {

std::vector<Vec3f> unseen_vertex_colors(const Mesh& mesh, const std::vector<uint32_t>& label, const Candidates& cand,
                                        int smoothing) {
  const size_t V = mesh.positions.size(), F = mesh.triangles.size();
  std::vector<Vec3f> color(V, Vec3f{0, 0, 0});
  std::vector<float> weight(V, 0.f);
  for (size_t f = 0; f < F; ++f) {
    if (label[f] == 0) continue;
    for (uint32_t i = cand.start[f]; i < cand.start[f + 1]; ++i) {
      if (cand.list[i].view + 1 != label[f]) continue;
      for (uint32_t v : mesh.triangles[f]) color[v] = color[v] + cand.list[i].color, weight[v] += 1.f;
      break;
    }
  }
  // Vertex adjacency (CSR) from the triangles' edges, both directions, duplicates kept (harmless).
  std::vector<uint32_t> start(V + 1, 0), nbr;
  for (const Tri& t : mesh.triangles)
    for (uint32_t v : t) start[v + 1] += 2;
  for (size_t v = 0; v < V; ++v) start[v + 1] += start[v];
  nbr.resize(start[V]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (const Tri& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = t[k], b = t[(k + 1) % 3];
        nbr[fill[a]++] = b, nbr[fill[b]++] = a;
      }
  }
  // Multi-source Dijkstra from the seen vertices.
  std::vector<float> dist(V, INFINITY);
  std::vector<uint8_t> seed(V, 0);
  using Item = std::pair<float, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  Vec3f mean{0, 0, 0};
  size_t seeds = 0;
  for (size_t v = 0; v < V; ++v)
    if (weight[v] > 0.f) {
      color[v] = color[v] * (1.f / weight[v]);
      dist[v] = 0.f, seed[v] = 1;
      queue.push({0.f, uint32_t(v)});
      mean = mean + color[v], ++seeds;
    }
  if (seeds) mean = mean * (1.f / float(seeds));
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
      const uint32_t w = nbr[i];
      const float nd = d + length(mesh.positions[w] - mesh.positions[v]);
      if (nd < dist[w]) dist[w] = nd, color[w] = color[v], queue.push({nd, w});
    }
  }
  for (size_t v = 0; v < V; ++v)
    if (!std::isfinite(dist[v])) color[v] = mean;
  // Harmonic smoothing of the unseen vertices (Jacobi: each pass reads the previous one).
  std::vector<Vec3f> next = color;
  for (int it = 0; it < smoothing; ++it) {
    for (size_t v = 0; v < V; ++v) {
      if (seed[v] || start[v] == start[v + 1]) continue;
      Vec3f s{0, 0, 0};
      for (uint32_t i = start[v]; i < start[v + 1]; ++i) s = s + color[nbr[i]];
      next[v] = s * (1.f / float(start[v + 1] - start[v]));
    }
    color.swap(next);
  }
  return color;
}

}  // namespace texforge::photo_impl
