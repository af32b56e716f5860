#include "unwrap/segment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <unordered_map>

namespace texforge::unwrap_impl {
namespace {

// Neighbour of face f across its corner-c edge, or kNone (boundary, non-manifold, other group).
uint32_t neighbor(const Topology& topo, const FaceGroups& groups, uint32_t f, int c) {
  const uint32_t o = topo.opposite[3 * size_t(f) + c];
  if (o == kNone) return kNone;
  const uint32_t g = o / 3;
  if (!groups.empty() && groups[g] != groups[f]) return kNone;
  return g;
}

double distance(Vec3d a, Vec3d b) { return length(a - b); }

}  // namespace

FaceGeometry face_geometry(const Mesh& mesh) {
  const size_t nf = mesh.triangles.size();
  FaceGeometry g;
  g.normal.resize(nf);
  g.centroid.resize(nf);
  g.area.resize(nf);
  g.degenerate.assign(nf, 0);
  double total = 0;
  for (size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.triangles[f];
    const Vec3d a = to_double(mesh.positions[t[0]]), b = to_double(mesh.positions[t[1]]),
                c = to_double(mesh.positions[t[2]]);
    const Vec3d n = cross(b - a, c - a);
    const double twice = length(n);
    g.area[f] = 0.5 * twice;
    g.normal[f] = twice > 0 ? n * (1 / twice) : Vec3d{};
    g.centroid[f] = (a + b + c) * (1.0 / 3);
    total += g.area[f];
  }
  for (size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.triangles[f];
    g.degenerate[f] = t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(g.area[f] > 1e-14 * total) ||
                      !std::isfinite(g.area[f]);
  }
  return g;
}

std::vector<std::vector<uint32_t>> connected_groups(const Topology& topo, const FaceGeometry& geo,
                                                    const FaceGroups& groups) {
  const uint32_t nf = uint32_t(geo.area.size());
  std::vector<uint8_t> seen(nf, 0);
  std::vector<std::vector<uint32_t>> out;
  std::vector<uint32_t> stack;
  for (uint32_t s = 0; s < nf; ++s) {
    if (seen[s] || geo.degenerate[s]) continue;
    std::vector<uint32_t> chart;
    stack.push_back(s);
    seen[s] = 1;
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      chart.push_back(f);
      for (int c = 0; c < 3; ++c) {
        const uint32_t g = neighbor(topo, groups, f, c);
        if (g != kNone && !seen[g] && !geo.degenerate[g]) seen[g] = 1, stack.push_back(g);
      }
    }
    std::sort(chart.begin(), chart.end());
    out.push_back(std::move(chart));
  }
  return out;
}

std::vector<std::vector<uint32_t>> grow_charts(const Mesh& mesh, const Topology& topo, const FaceGeometry& geo,
                                               const FaceGroups& groups, const ChartOptions& options) {
  const uint32_t nf = uint32_t(geo.area.size());
  const double cos_max = std::cos(options.max_normal_deviation_deg * std::numbers::pi / 180);
  std::vector<uint32_t> chart_of(nf, kNone);
  std::vector<std::vector<uint32_t>> charts;
  std::vector<Vec3d> chart_normal;  // area-weighted normal sums

  // Seeds come from a front of faces next to finished charts, so charts tile the surface in
  // order instead of leaving slivers between them; a new component starts at its lowest face.
  std::queue<uint32_t> front;
  uint32_t next_scan = 0;
  struct Candidate {
    double cost;
    uint32_t face;
    bool operator>(const Candidate& o) const { return cost != o.cost ? cost > o.cost : face > o.face; }
  };
  std::vector<uint32_t> queued_in(nf, kNone);  // chart id whose queue holds the face

  while (true) {
    uint32_t seed = kNone;
    while (!front.empty() && seed == kNone) {
      const uint32_t f = front.front();
      front.pop();
      if (chart_of[f] == kNone && !geo.degenerate[f]) seed = f;
    }
    while (seed == kNone && next_scan < nf) {
      if (chart_of[next_scan] == kNone && !geo.degenerate[next_scan]) seed = next_scan;
      ++next_scan;
    }
    if (seed == kNone) break;

    const uint32_t id = uint32_t(charts.size());
    charts.emplace_back();
    std::vector<uint32_t>& chart = charts.back();
    Vec3d nsum{};
    double area = 0;
    const Vec3d origin = geo.centroid[seed];
    std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> heap;
    heap.push({0, seed});
    queued_in[seed] = id;
    while (!heap.empty()) {
      const uint32_t f = heap.top().face;
      heap.pop();
      if (chart_of[f] != kNone) continue;
      const Vec3d mean = normalized(nsum);
      if (!chart.empty() && dot(mean, geo.normal[f]) < cos_max) {
        queued_in[f] = kNone;  // may be reached again by this chart after the mean moves
        continue;
      }
      chart_of[f] = id;
      chart.push_back(f);
      nsum = nsum + geo.normal[f] * geo.area[f];
      area += geo.area[f];
      const Vec3d m2 = normalized(nsum);
      const double radius = std::sqrt(area / std::numbers::pi) + 1e-300;
      for (int c = 0; c < 3; ++c) {
        const uint32_t g = neighbor(topo, groups, f, c);
        if (g == kNone || chart_of[g] != kNone || geo.degenerate[g]) continue;
        if (queued_in[g] == id) continue;
        // Cost: normal deviation, distance from the seed relative to the chart's size, and a
        // bonus for faces that close a concavity (two or three edges already in the chart).
        int inside = 0;
        for (int d = 0; d < 3; ++d) {
          const uint32_t h = neighbor(topo, groups, g, d);
          inside += h != kNone && chart_of[h] == id;
        }
        const double dev = 1 - dot(m2, geo.normal[g]);
        const double cost = dev / (1 - cos_max) + 0.25 * distance(geo.centroid[g], origin) / radius - 0.5 * (inside - 1);
        heap.push({cost, g});
        queued_in[g] = id;
      }
    }
    chart_normal.push_back(nsum);
    for (uint32_t f : chart)
      for (int c = 0; c < 3; ++c) {
        const uint32_t g = neighbor(topo, groups, f, c);
        if (g != kNone && chart_of[g] == kNone) front.push(g);
      }
  }

  // Merge tiny charts into the neighbour they share the longest boundary with, when the merged
  // normal cone still fits. Largest-first order keeps the result deterministic.
  const auto& pos = mesh.positions;
  auto edge_length = [&](uint32_t f, int c) {
    const Tri& t = mesh.triangles[f];
    return distance(to_double(pos[t[c]]), to_double(pos[t[(c + 1) % 3]]));
  };
  std::vector<uint32_t> order(charts.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return charts[a].size() < charts[b].size(); });
  for (uint32_t small : order) {
    if (charts[small].empty() || charts[small].size() >= options.min_chart_faces) continue;
    std::unordered_map<uint32_t, double> shared;
    for (uint32_t f : charts[small])
      for (int c = 0; c < 3; ++c) {
        const uint32_t g = neighbor(topo, groups, f, c);
        if (g != kNone && chart_of[g] != small) shared[chart_of[g]] += edge_length(f, c);
      }
    uint32_t best = kNone;
    double best_len = 0;
    for (const auto& [other, len] : shared)
      if (len > best_len || (len == best_len && other < best)) best = other, best_len = len;
    if (best == kNone) continue;
    const Vec3d merged = normalized(chart_normal[best] + chart_normal[small]);
    bool fits = true;
    for (uint32_t f : charts[small]) fits = fits && dot(merged, geo.normal[f]) >= cos_max;
    if (!fits) continue;
    for (uint32_t f : charts[small]) chart_of[f] = best, charts[best].push_back(f);
    chart_normal[best] = chart_normal[best] + chart_normal[small];
    charts[small].clear();
  }
  std::vector<std::vector<uint32_t>> out;
  for (auto& c : charts)
    if (!c.empty()) {
      std::sort(c.begin(), c.end());
      out.push_back(std::move(c));
    }
  return out;
}

std::array<std::vector<uint32_t>, 2> split_chart(const Topology& topo, const FaceGeometry& geo,
                                                 std::span<const uint32_t> faces) {
  const uint32_t n = uint32_t(faces.size());
  std::unordered_map<uint32_t, uint32_t> local;
  local.reserve(2 * n);
  for (uint32_t i = 0; i < n; ++i) local.emplace(faces[i], i);
  std::vector<std::array<uint32_t, 3>> adj(n);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const uint32_t o = topo.opposite[3 * size_t(faces[i]) + c];
      auto it = o == kNone ? local.end() : local.find(o / 3);
      adj[i][c] = it == local.end() ? kNone : it->second;
    }
  std::vector<double> dist(n);
  std::vector<uint8_t> label(n);
  auto dijkstra = [&](std::initializer_list<uint32_t> sources) {
    std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    uint8_t l = 0;
    for (uint32_t s : sources) dist[s] = 0, label[s] = l++, heap.push({0, s});
    while (!heap.empty()) {
      const auto [d, f] = heap.top();
      heap.pop();
      if (d > dist[f]) continue;
      for (uint32_t g : adj[f]) {
        if (g == kNone) continue;
        const double nd = d + distance(geo.centroid[faces[f]], geo.centroid[faces[g]]) + 1e-30;
        if (nd < dist[g]) dist[g] = nd, label[g] = label[f], heap.push({nd, g});
      }
    }
  };
  auto farthest = [&] {
    uint32_t best = 0;
    for (uint32_t i = 0; i < n; ++i)
      if (std::isfinite(dist[i]) && dist[i] > dist[best]) best = i;
    return best;
  };
  dijkstra({0});
  const uint32_t a = farthest();
  dijkstra({a});
  uint32_t b = farthest();
  if (b == a) b = a == 0 ? 1 : 0;
  dijkstra({a, b});
  std::array<std::vector<uint32_t>, 2> out;
  for (uint32_t i = 0; i < n; ++i) {
    // Faces unreachable from either seed (the input was not connected) go with the second half.
    out[std::isfinite(dist[i]) ? label[i] : 1].push_back(faces[i]);
  }
  return out;
}

}  // namespace texforge::unwrap_impl
