// Weathering degree map (the paper's chapter 5, after Wang et al. 2006, "Appearance manifolds for
// modeling time-variant appearance of materials").
//
//   1. Appearance space: every albedo pixel as a point in CIELAB (D65). Lab rather than linear RGB:
//      its Euclidean distance follows perceived colour difference roughly uniformly, so the k-NN
//      and epsilon rules treat dark rust (squeezed into a corner of linear RGB, where distances are
//      tiny) and bright paint alike; the paper's distances are meant as appearance differences.
//   2. Quantisation (multi-megapixel photos): a fine grid over the colours' bounding box (at most
//      1024 cells a side) and, when it holds more than max_nodes occupied cells, the coarsest
//      integer multiple of it that still has at most max_nodes occupied cells. A node is the mean
//      colour of its cell's pixels, weighted by their count; every pixel maps to its cell's node.
//      A grid rather than k-means: its nodes are spread evenly over the manifold, so the sparse
//      colours between clean and weathered (the transition, the part the geodesics run through)
//      keep nodes at the same spacing as the dense ones and the epsilon rule does not cut them off.
//   3. Graph: k-rule (each node to its k nearest nodes, nanoflann kd-tree, symmetrised), then the
//      epsilon rule (edges longer than epsilon_factor x the mean edge are cut). When that leaves a
//      seed in a component without seeds of the other class, the component is joined to its
//      nearest node outside it (repeatedly, shortest link first): the seeds must see each other.
//   4. Seed expansion (lambda): phi = graph shortest path, Phi = min phi between X'0 and X'1;
//      X1 = {x | phi(x, X'0) > lambda Phi}, X0 = {x | phi(x, X'1) > lambda Phi}; a node in both
//      goes to the class whose seeds are farther away in the other's sense (d0 > d1 -> X1).
//   5. Degree: multi-source Dijkstra from X0 (d0) and from X1 (d1), degree = d0 / (d0 + d1). Nodes
//      with no path to the seeds take the degree of their nearest (Lab) connected node.
#include <nanoflann.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

using Lab3 = std::array<float, 3>;
constexpr float kInf = std::numeric_limits<float>::infinity();

// nanoflann's dataset adaptor over a vector of points.
struct Cloud {
  const std::vector<Lab3>& points;
  size_t kdtree_get_point_count() const { return points.size(); }
  float kdtree_get_pt(size_t i, size_t d) const { return points[i][d]; }
  template <typename Box> bool kdtree_get_bbox(Box&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3, uint32_t>;

// ---- 1. Appearance space ------------------------------------------------------------------------

float lab_f(float t) {
  constexpr float d = 6.f / 29.f;
  return t > d * d * d ? std::cbrt(t) : t / (3.f * d * d) + 4.f / 29.f;
}
Lab3 lab_from_linear(float r, float g, float b) {
  const float x = (0.4124564f * r + 0.3575761f * g + 0.1804375f * b) / 0.95047f;
  const float y = 0.2126729f * r + 0.7151522f * g + 0.0721750f * b;
  const float z = (0.0193339f * r + 0.1191920f * g + 0.9503041f * b) / 1.08883f;
  const float fx = lab_f(x), fy = lab_f(y), fz = lab_f(z);
  return {116.f * fy - 16.f, 500.f * (fx - fy), 200.f * (fy - fz)};
}

// Every pixel's Lab colour. u8/u16 are sRGB-encoded unless tagged linear; f32 is linear unless
// tagged sRGB. Grey images are read as R = G = B; alpha is ignored.
std::vector<Lab3> albedo_lab(const Image& albedo) {
  if (albedo.empty()) throw Error("weathering_degree_map: the albedo is empty");
  if (albedo.channels < 1 || albedo.channels > 4 || albedo.data.size() != albedo.row_bytes() * size_t(albedo.height))
    throw Error("weathering_degree_map: the albedo's buffer does not match its size");
  const bool srgb = albedo.color_space == ColorSpace::srgb;
  std::vector<float> lut;
  if (albedo.type != PixelType::f32) {
    const int levels = albedo.type == PixelType::u8 ? 256 : 65536;
    lut.resize(size_t(levels));
    for (int i = 0; i < levels; ++i) {
      const float v = float(i) / float(levels - 1);
      lut[size_t(i)] = srgb ? srgb_to_linear(v) : v;
    }
  }
  const int colour_channels = albedo.channels >= 3 ? 3 : 1;
  const size_t n = size_t(albedo.width) * albedo.height;
  std::vector<Lab3> lab(n);
  const size_t bad = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 1 << 14), std::numeric_limits<size_t>::max(),
      [&](const tbb::blocked_range<size_t>& r, size_t first_bad) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
          float rgb[3] = {0, 0, 0};
          for (int c = 0; c < colour_channels; ++c) {
            const size_t at = i * size_t(albedo.channels) + size_t(c);
            if (albedo.type == PixelType::u8) {
              rgb[c] = lut[albedo.data[at]];
            } else if (albedo.type == PixelType::u16) {
              rgb[c] = lut[reinterpret_cast<const uint16_t*>(albedo.data.data())[at]];
            } else {
              const float v = reinterpret_cast<const float*>(albedo.data.data())[at];
              if (!std::isfinite(v)) first_bad = std::min(first_bad, i);
              const float c01 = std::isfinite(v) ? std::max(0.f, v) : 0.f;
              rgb[c] = srgb ? srgb_to_linear(std::min(c01, 1.f)) : c01;
            }
          }
          if (colour_channels == 1) rgb[1] = rgb[2] = rgb[0];
          lab[i] = lab_from_linear(rgb[0], rgb[1], rgb[2]);
        }
        return first_bad;
      },
      [](size_t a, size_t b) { return std::min(a, b); });
  if (bad != std::numeric_limits<size_t>::max())
    throw Error("weathering_degree_map: the albedo has a non-finite value at pixel (" + std::to_string(bad % albedo.width) +
                ", " + std::to_string(bad / albedo.width) + ")");
  return lab;
}

// ---- 2. Quantisation ----------------------------------------------------------------------------

struct Nodes {
  std::vector<Lab3> colour;          // the mean Lab colour of the node's pixels
  std::vector<uint32_t> weight;      // its pixel count
  std::vector<uint32_t> of_pixel;    // pixel -> node
};

constexpr int kFineCells = 1024;  // per axis: 10 bits per coordinate in a 30-bit key

uint32_t pack(uint32_t x, uint32_t y, uint32_t z) { return (x << 20) | (y << 10) | z; }

Nodes quantise(const std::vector<Lab3>& lab, int max_nodes) {
  const size_t n = lab.size();
  using Box = std::array<float, 6>;
  const Box box = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 1 << 14), Box{kInf, kInf, kInf, -kInf, -kInf, -kInf},
      [&](const tbb::blocked_range<size_t>& r, Box b) {
        for (size_t i = r.begin(); i < r.end(); ++i)
          for (int c = 0; c < 3; ++c) b[c] = std::min(b[c], lab[i][c]), b[3 + c] = std::max(b[3 + c], lab[i][c]);
        return b;
      },
      [](Box a, const Box& b) {
        for (int c = 0; c < 3; ++c) a[c] = std::min(a[c], b[c]), a[3 + c] = std::max(a[3 + c], b[3 + c]);
        return a;
      });
  const float extent = std::max({box[3] - box[0], box[4] - box[1], box[5] - box[2]});
  if (!(extent > 0)) throw Error("weathering_degree_map: the albedo is one constant colour: there is nothing to grade");
  const float cell = extent / float(kFineCells - 1);

  // Fine cells: sort (cell key, pixel) pairs; each run of one key is one occupied cell.
  std::vector<uint64_t> keyed(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      uint32_t q[3];
      for (int c = 0; c < 3; ++c) q[c] = uint32_t(std::min(kFineCells - 1, int((lab[i][c] - box[c]) / cell)));
      keyed[i] = (uint64_t(pack(q[0], q[1], q[2])) << 32) | uint64_t(i);
    }
  });
  tbb::parallel_sort(keyed.begin(), keyed.end());
  std::vector<uint32_t> fine_key;      // per fine cell
  std::vector<uint32_t> fine_start;    // its first index in `keyed`
  for (size_t i = 0; i < n; ++i) {
    const uint32_t key = uint32_t(keyed[i] >> 32);
    if (fine_key.empty() || fine_key.back() != key) fine_key.push_back(key), fine_start.push_back(uint32_t(i));
  }
  fine_start.push_back(uint32_t(n));
  const size_t fine = fine_key.size();

  // Coarse cells: the smallest multiple m of the fine cell with at most max_nodes occupied cells.
  auto coarse_key = [&](uint32_t key, uint32_t m) {
    return pack(((key >> 20) & 1023u) / m, ((key >> 10) & 1023u) / m, (key & 1023u) / m);
  };
  auto occupied = [&](uint32_t m) {  // occupied coarse cells, counted in a bitmap of the coarse grid
    const uint64_t side = (kFineCells - 1) / m + 1;
    std::vector<uint64_t> bits((side * side * side + 63) / 64, 0);
    size_t count = 0;
    for (size_t f = 0; f < fine; ++f) {
      const uint32_t k = fine_key[f];
      const uint64_t cell = ((uint64_t((k >> 20) & 1023u) / m) * side + ((k >> 10) & 1023u) / m) * side + (k & 1023u) / m;
      uint64_t& word = bits[cell >> 6];
      const uint64_t bit = uint64_t(1) << (cell & 63);
      count += (word & bit) == 0;
      word |= bit;
    }
    return count;
  };
  uint32_t m = 1;
  if (fine > size_t(max_nodes)) {
    uint32_t lo = 1, hi = kFineCells;  // occupied(lo) > max_nodes >= occupied(hi) (hi: one cell)
    while (hi - lo > 1) {
      const uint32_t mid = (lo + hi) / 2;
      (occupied(mid) > size_t(max_nodes) ? lo : hi) = mid;
    }
    m = hi;
  }
  // Node per coarse cell (fine cells are sorted by key but not by coarse key: sort their ids).
  std::vector<uint32_t> order(fine);
  std::iota(order.begin(), order.end(), 0u);
  if (m > 1) tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
      return coarse_key(fine_key[a], m) < coarse_key(fine_key[b], m);
    });
  std::vector<uint32_t> node_of_fine(fine);
  Nodes nodes;
  std::vector<std::array<double, 3>> sum;
  for (size_t j = 0; j < fine; ++j) {
    const uint32_t f = order[j];
    if (j == 0 || coarse_key(fine_key[f], m) != coarse_key(fine_key[order[j - 1]], m)) {
      sum.push_back({0, 0, 0});
      nodes.weight.push_back(0);
    }
    node_of_fine[f] = uint32_t(sum.size() - 1);
  }
  // Weighted means, then pixel -> node.
  nodes.of_pixel.resize(n);
  for (size_t f = 0; f < fine; ++f) {
    const uint32_t v = node_of_fine[f];
    for (uint32_t i = fine_start[f]; i < fine_start[f + 1]; ++i) {
      const uint32_t p = uint32_t(keyed[i]);
      for (int c = 0; c < 3; ++c) sum[v][c] += lab[p][c];
      nodes.of_pixel[p] = v;
    }
    nodes.weight[v] += fine_start[f + 1] - fine_start[f];
  }
  nodes.colour.resize(sum.size());
  for (size_t v = 0; v < sum.size(); ++v)
    for (int c = 0; c < 3; ++c) nodes.colour[v][c] = float(sum[v][c] / double(nodes.weight[v]));
  return nodes;
}

// ---- 3. Graph -----------------------------------------------------------------------------------

struct Edge {
  uint32_t a, b;
  float length;
};

// Union-find over node ids.
struct Components {
  std::vector<uint32_t> parent;
  explicit Components(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  }
  void join(uint32_t a, uint32_t b) { parent[find(a)] = find(b); }
};

// k-rule + epsilon rule; returns the kept edges (a < b, no duplicates).
std::vector<Edge> knn_edges(const std::vector<Lab3>& colour, int k, float epsilon_factor) {
  const size_t n = colour.size();
  const size_t kk = std::min(size_t(k), n - 1);
  const Cloud cloud{colour};
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  std::vector<Edge> edges(n * kk);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<uint32_t> idx(kk + 1);
    std::vector<float> d2(kk + 1);
    for (size_t v = r.begin(); v < r.end(); ++v) {
      const size_t found = tree.knnSearch(colour[v].data(), kk + 1, idx.data(), d2.data());
      size_t out = 0;
      for (size_t j = 0; j < found && out < kk; ++j) {
        if (idx[j] == v) continue;
        const uint32_t a = std::min(uint32_t(v), idx[j]), b = std::max(uint32_t(v), idx[j]);
        edges[v * kk + out++] = {a, b, std::sqrt(d2[j])};
      }
      for (; out < kk; ++out) edges[v * kk + out] = {uint32_t(v), uint32_t(v), -1.f};  // none (never: nodes are distinct)
    }
  });
  std::erase_if(edges, [](const Edge& e) { return e.length < 0; });
  tbb::parallel_sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  edges.erase(std::unique(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.a == y.a && x.b == y.b; }),
              edges.end());
  double mean = 0;
  for (const Edge& e : edges) mean += e.length;
  mean /= double(std::max<size_t>(1, edges.size()));
  const float epsilon = float(epsilon_factor * mean);
  std::erase_if(edges, [&](const Edge& e) { return e.length > epsilon; });
  return edges;
}

// Joins every component that holds seeds of one class only to the nearest node outside it, until
// each seed's component holds both classes. `cls`: per node 0 none, 1 clean seed, 2 weathered seed.
// Returns the number of links added.
int bridge_seeds(const std::vector<Lab3>& colour, const std::vector<uint8_t>& cls, std::vector<Edge>& edges) {
  const size_t n = colour.size();
  Components comps(n);
  for (const Edge& e : edges) comps.join(e.a, e.b);
  int added = 0;
  for (;;) {
    std::vector<uint8_t> classes(n, 0);  // per root: bit 0 clean, bit 1 weathered
    for (uint32_t v = 0; v < n; ++v)
      if (cls[v]) classes[comps.find(v)] |= cls[v];
    std::vector<size_t> size(n, 0);
    for (uint32_t v = 0; v < n; ++v) ++size[comps.find(v)];
    // The smallest component with seeds of one class only.
    uint32_t lacking = UINT32_MAX;
    for (uint32_t r = 0; r < n; ++r)
      if ((classes[r] == 1 || classes[r] == 2) && (lacking == UINT32_MAX || size[r] < size[lacking])) lacking = r;
    if (lacking == UINT32_MAX) return added;
    std::vector<Lab3> outside;
    std::vector<uint32_t> outside_id;
    for (uint32_t v = 0; v < n; ++v)
      if (comps.find(v) != lacking) outside.push_back(colour[v]), outside_id.push_back(v);
    const Cloud cloud{outside};
    KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    Edge best{0, 0, kInf};
    for (uint32_t v = 0; v < n; ++v) {
      if (comps.find(v) != lacking) continue;
      uint32_t j = 0;
      float d2 = 0;
      tree.knnSearch(colour[v].data(), 1, &j, &d2);
      if (std::sqrt(d2) < best.length) best = {std::min(v, outside_id[j]), std::max(v, outside_id[j]), std::sqrt(d2)};
    }
    edges.push_back(best);
    comps.join(best.a, best.b);
    ++added;
  }
}

// Compressed adjacency.
struct Graph {
  std::vector<uint32_t> offset, target;
  std::vector<float> length;
};
Graph make_graph(size_t n, const std::vector<Edge>& edges) {
  Graph g;
  g.offset.assign(n + 1, 0);
  for (const Edge& e : edges) ++g.offset[e.a + 1], ++g.offset[e.b + 1];
  for (size_t v = 0; v < n; ++v) g.offset[v + 1] += g.offset[v];
  g.target.resize(g.offset[n]);
  g.length.resize(g.offset[n]);
  std::vector<uint32_t> at(g.offset.begin(), g.offset.end() - 1);
  for (const Edge& e : edges) {
    g.target[at[e.a]] = e.b, g.length[at[e.a]++] = e.length;
    g.target[at[e.b]] = e.a, g.length[at[e.b]++] = e.length;
  }
  return g;
}

// Multi-source Dijkstra: every node's graph distance to the nearest source (inf: no path).
std::vector<float> dijkstra(const Graph& g, const std::vector<uint32_t>& sources) {
  const size_t n = g.offset.size() - 1;
  std::vector<float> d(n, kInf);
  using Item = std::pair<float, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (uint32_t s : sources) d[s] = 0, queue.push({0.f, s});
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (dv > d[v]) continue;
    for (uint32_t e = g.offset[v]; e < g.offset[v + 1]; ++e) {
      const float du = dv + g.length[e];
      if (du < d[g.target[e]]) d[g.target[e]] = du, queue.push({du, g.target[e]});
    }
  }
  return d;
}

std::string at(const Pixel& p) { return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")"; }

}  // namespace

DegreeResult weathering_degree_map(const Image& albedo, const DegreeSeeds& seeds, const DegreeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.k < 1) throw Error("weathering_degree_map: k must be at least 1");
  if (!(options.epsilon_factor > 0)) throw Error("weathering_degree_map: epsilon_factor must be positive");
  if (!(options.lambda > 0 && options.lambda <= 1)) throw Error("weathering_degree_map: lambda must be in (0, 1]");
  if (options.max_nodes < 2) throw Error("weathering_degree_map: max_nodes must be at least 2");
  if (!(options.smooth <= 1000)) throw Error("weathering_degree_map: smooth must be at most 1000 pixels");
  if (albedo.empty()) throw Error("weathering_degree_map: the albedo is empty");
  if (seeds.weathered.empty() && seeds.clean.empty())
    throw Error("weathering_degree_map: no seeds: mark at least one weathered and one clean pixel");
  if (seeds.weathered.empty()) throw Error("weathering_degree_map: no weathered seeds (X'1): all seeds are clean");
  if (seeds.clean.empty()) throw Error("weathering_degree_map: no clean seeds (X'0): all seeds are weathered");
  const int w = albedo.width, h = albedo.height;
  std::vector<uint8_t> seed_pixel(size_t(w) * h, 0);  // 1 clean, 2 weathered
  for (int c = 1; c <= 2; ++c)
    for (const Pixel& p : c == 1 ? seeds.clean : seeds.weathered) {
      if (p.x < 0 || p.y < 0 || p.x >= w || p.y >= h)
        throw Error(std::string("weathering_degree_map: ") + (c == 1 ? "clean" : "weathered") + " seed " + at(p) +
                    " is outside the " + std::to_string(w) + "x" + std::to_string(h) + " albedo");
      uint8_t& s = seed_pixel[size_t(p.y) * w + p.x];
      if (s && s != c) throw Error("weathering_degree_map: pixel " + at(p) + " is both a weathered and a clean seed");
      s = uint8_t(c);
    }

  const std::vector<Lab3> lab = albedo_lab(albedo);
  const Nodes nodes = quantise(lab, options.max_nodes);
  const size_t n = nodes.colour.size();
  if (n < 2) throw Error("weathering_degree_map: the albedo has a single colour: there is nothing to grade");

  // Seeds -> their nodes.
  std::vector<uint8_t> node_seed(n, 0);
  std::vector<Pixel> node_seed_pixel(n);
  for (int c = 1; c <= 2; ++c)
    for (const Pixel& p : c == 1 ? seeds.clean : seeds.weathered) {
      const uint32_t v = nodes.of_pixel[size_t(p.y) * w + p.x];
      if (node_seed[v] && node_seed[v] != c)
        throw Error("weathering_degree_map: " + std::string(c == 1 ? "clean" : "weathered") + " seed " + at(p) + " and " +
                    (c == 1 ? "weathered" : "clean") + " seed " + at(node_seed_pixel[v]) +
                    " have the same colour (one appearance node)");
      node_seed[v] = uint8_t(c), node_seed_pixel[v] = p;
    }
  std::vector<uint32_t> seed0, seed1;
  for (uint32_t v = 0; v < n; ++v)
    if (node_seed[v] == 1) seed0.push_back(v);
    else if (node_seed[v] == 2) seed1.push_back(v);

  std::vector<Edge> edges = knn_edges(nodes.colour, options.k, options.epsilon_factor);
  bridge_seeds(nodes.colour, node_seed, edges);
  const Graph graph = make_graph(n, edges);

  // Seed expansion.
  const std::vector<float> from0 = dijkstra(graph, seed0), from1 = dijkstra(graph, seed1);
  float phi = kInf;
  for (uint32_t v : seed1) phi = std::min(phi, from0[v]);
  if (!std::isfinite(phi) || !(phi > 0)) throw Error("weathering_degree_map: the clean and weathered seeds are not connected in the appearance graph");
  const float threshold = options.lambda * phi;
  std::vector<uint8_t> node_class(n, 0);
  std::vector<uint32_t> x0, x1;
  for (uint32_t v = 0; v < n; ++v) {
    const bool in1 = std::isfinite(from0[v]) && from0[v] > threshold;
    const bool in0 = std::isfinite(from1[v]) && from1[v] > threshold;
    uint8_t c = node_seed[v];
    if (!c && in1 && in0) c = from0[v] > from1[v] ? 2 : 1;
    else if (!c) c = in1 ? 2 : in0 ? 1 : 0;
    node_class[v] = c;
    if (c == 1) x0.push_back(v);
    if (c == 2) x1.push_back(v);
  }

  // Degrees.
  const std::vector<float> d0 = dijkstra(graph, x0), d1 = dijkstra(graph, x1);
  std::vector<float> degree(n, -1.f);
  std::vector<Lab3> connected;
  std::vector<uint32_t> connected_id;
  for (uint32_t v = 0; v < n; ++v)
    if (std::isfinite(d0[v]) && std::isfinite(d1[v])) {
      degree[v] = node_class[v] == 2 ? 1.f : node_class[v] == 1 ? 0.f : d0[v] / (d0[v] + d1[v]);
      connected.push_back(nodes.colour[v]), connected_id.push_back(v);
    }
  int unreachable = 0;
  if (connected.size() < n) {
    const Cloud cloud{connected};
    KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    for (uint32_t v = 0; v < n; ++v) {
      if (degree[v] >= 0) continue;
      uint32_t j = 0;
      float d2 = 0;
      tree.knnSearch(nodes.colour[v].data(), 1, &j, &d2);
      degree[v] = degree[connected_id[j]];
      node_class[v] = 0;
      ++unreachable;
    }
  }

  DegreeResult result;
  result.degree = make_image(w, h, 1, PixelType::f32, ColorSpace::linear);
  result.seed_class = make_image(w, h, 1, PixelType::u8, ColorSpace::linear);
  float* out = reinterpret_cast<float*>(result.degree.data.data());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, size_t(w) * h, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const uint32_t v = nodes.of_pixel[i];
      out[i] = degree[v];
      result.seed_class.data[i] = node_class[v];
    }
  });
  const double sigma = options.smooth < 0 ? std::min(w, h) / 64.0 : double(options.smooth);
  if (sigma > 0) {
    cv::Mat m(h, w, CV_32F, out);
    cv::GaussianBlur(m, m, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  }
  result.nodes = int(n);
  result.edges = int(edges.size());
  result.unreachable_nodes = unreachable;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

Image degree_color_view(const DegreeResult& result) {
  const Image& d = result.degree;
  if (d.empty() || d.channels != 1 || d.type != PixelType::f32 || d.data.size() != d.row_bytes() * size_t(d.height))
    throw Error("degree_color_view: the degree map must be a non-empty 1-channel f32 image");
  const Image& s = result.seed_class;
  const bool classes = !s.empty();
  if (classes && (s.width != d.width || s.height != d.height || s.channels != 1 || s.type != PixelType::u8 ||
                  s.data.size() != s.row_bytes() * size_t(s.height)))
    throw Error("degree_color_view: seed_class must be a 1-channel u8 image of the degree map's size");
  Image view = make_image(d.width, d.height, 3, PixelType::u8, ColorSpace::srgb);
  const float* deg = reinterpret_cast<const float*>(d.data.data());
  const size_t n = size_t(d.width) * d.height;
  for (size_t i = 0; i < n; ++i) {
    uint8_t* rgb = view.data.data() + 3 * i;
    const uint8_t c = classes ? s.data[i] : 0;
    if (c == 2) {
      rgb[0] = 255, rgb[1] = 0, rgb[2] = 0;
    } else if (c == 1) {
      rgb[0] = 0, rgb[1] = 255, rgb[2] = 0;
    } else {
      const float t = std::isfinite(deg[i]) ? std::clamp(deg[i], 0.f, 1.f) : 0.f;
      const auto q = uint8_t(std::lround(t * 255.f));
      rgb[0] = q, rgb[1] = q, rgb[2] = uint8_t(255 - q);
    }
  }
  return view;
}

}  // namespace texforge
