#include "unwrap/pack.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>

#include "core/error.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr int kEmpty = std::numeric_limits<int>::max();
constexpr int kMaskPasses = 8;         // most strip packings on real masks in the single-atlas density search
constexpr size_t kMaskCharts = 2000;  // more charts than this: the Tetris horizon (each mask pass costs ~charts x rows)
constexpr size_t kEightCharts = 120;  // up to this many charts, 8 orientations (45-degree steps) instead of 4
constexpr int kRowStep = 4;     // the mask packer tests rows about 1/kRowStep of a chart's size apart

// A shape on the texel grid: per column, the lowest texel row the dilated mask needs free and the
// row above the highest raw texel (what the horizon rises to). kEmpty = no texel in that column.
struct Profile {
  int width = 0, height = 0;          // dilated extent
  std::vector<int> bottom, top;       // per column
};

struct Transform {
  double c = 1, s = 0;  // rotation cos/sin, already multiplied by the density
  double tx = 0, ty = 0;
  Vec2d apply(Vec2d p) const { return {c * p.x - s * p.y + tx, s * p.x + c * p.y + ty}; }
};

// A texel mask, row-major, 64 texels per word.
struct BitMask {
  int width = 0, height = 0, words = 0;
  std::vector<uint64_t> bits;
  void resize(int w, int h) {
    width = w, height = h, words = (w + 63) / 64;
    bits.assign(size_t(words) * h, 0);
  }
  void set(int x, int y) { bits[size_t(y) * words + (x >> 6)] |= uint64_t(1) << (x & 63); }
  uint64_t* row(int y) { return bits.data() + size_t(y) * words; }
  const uint64_t* row(int y) const { return bits.data() + size_t(y) * words; }
};

// Square (Chebyshev) dilation by `pad` texels.
BitMask dilate(const BitMask& m, int pad) {
  BitMask h;
  h.resize(m.width, m.height);
  for (int y = 0; y < m.height; ++y) {
    const uint64_t* src = m.row(y);
    uint64_t* dst = h.row(y);
    for (int k = 0; k < m.words; ++k) {
      uint64_t v = src[k];
      for (int d = 1; d <= pad; ++d) {
        v |= src[k] << d | src[k] >> d;
        if (k > 0) v |= src[k - 1] >> (64 - d);
        if (k + 1 < m.words) v |= src[k + 1] << (64 - d);
      }
      dst[k] = v;
    }
  }
  BitMask out;
  out.resize(m.width, m.height);
  for (int y = 0; y < m.height; ++y)
    for (int d = -pad; d <= pad; ++d) {
      const int yy = y + d;
      if (yy < 0 || yy >= m.height) continue;
      for (int k = 0; k < m.words; ++k) out.row(y)[k] |= h.row(yy)[k];
    }
  return out;
}

struct Item {  // one chart at one rotation, or one block
  Profile profile;
  Transform transform;  // local -> item texel coordinates (charts only)
};

}  // namespace

MinRect min_area_rect(const std::vector<Vec2d>& pts) {
  MinRect out;
  std::vector<Vec2d> p = pts;
  std::sort(p.begin(), p.end(), [](Vec2d a, Vec2d b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return out;
  std::vector<Vec2d> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 1] - hull[k - 2], p[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 1] - hull[k - 2], p[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = p[i];
  }
  hull.resize(k - 1);
  double best_area = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < hull.size(); ++i) {
    const Vec2d e = hull[(i + 1) % hull.size()] - hull[i];
    const double len = std::sqrt(e.x * e.x + e.y * e.y);
    if (len <= 0) continue;
    const Vec2d ux{e.x / len, e.y / len}, uy{-ux.y, ux.x};
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (Vec2d q : hull) {
      const double a = q.x * ux.x + q.y * ux.y, b = q.x * uy.x + q.y * uy.y;
      x0 = std::min(x0, a), x1 = std::max(x1, a), y0 = std::min(y0, b), y1 = std::max(y1, b);
    }
    const double area = (x1 - x0) * (y1 - y0);
    if (area < best_area) best_area = area, out.angle = -std::atan2(e.y, e.x), out.along = x1 - x0, out.across = y1 - y0;
  }
  return out;
}

double MinRect::aspect() const {
  const double lo = std::min(along, across), hi = std::max(along, across);
  return lo > 0 ? hi / lo : 1.0;
}

std::vector<uint32_t> cut_long_chart(const std::vector<Vec2d>& uv, const std::vector<Tri>& tris, double max_aspect,
                                     uint32_t* pieces) {
  const size_t nf = tris.size();
  std::vector<uint32_t> label(nf, 0);
  *pieces = 1;
  const MinRect rect = min_area_rect(uv);
  if (nf < 2 || !(rect.aspect() > max_aspect)) return label;
  // The long axis in the chart's frame, and each face's position along it.
  const double a = rect.angle + (rect.along >= rect.across ? 0.0 : std::numbers::pi / 2);
  const Vec2d axis{std::cos(a), -std::sin(a)};  // rotation by `angle` maps the rectangle's first edge onto +x
  std::vector<double> t(nf);
  double t0 = 1e300, t1 = -1e300;
  for (Vec2d p : uv) {
    const double v = p.x * axis.x + p.y * axis.y;
    t0 = std::min(t0, v), t1 = std::max(t1, v);
  }
  for (size_t f = 0; f < nf; ++f) {
    const Vec2d c = (uv[tris[f][0]] + uv[tris[f][1]] + uv[tris[f][2]]) * (1.0 / 3.0);
    t[f] = c.x * axis.x + c.y * axis.y;
  }
  // Inner edges (two faces sharing both local vertices) and the seam each would add when a cut
  // at position T separates their faces: an edge is cut for T between its faces' positions.
  constexpr int kBins = 256;
  std::vector<double> cost(kBins + 1, 0.0);
  const double span = t1 - t0;
  auto bin = [&](double v) { return std::clamp(int((v - t0) / span * kBins), 0, kBins); };
  struct Edge {
    uint32_t lo, hi, face;
  };
  std::vector<Edge> edges;  // every face edge by its sorted local vertex pair; pairs are inner edges
  edges.reserve(3 * nf);
  for (uint32_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = tris[f][k], v = tris[f][(k + 1) % 3];
      edges.push_back({std::min(u, v), std::max(u, v), f});
    }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& a, const Edge& b) { return a.lo != b.lo ? a.lo < b.lo : a.hi != b.hi ? a.hi < b.hi : a.face < b.face; });
  std::vector<std::vector<uint32_t>> adj(nf);
  for (size_t i = 0; i + 1 < edges.size(); ++i) {
    const Edge& e = edges[i];
    if (edges[i + 1].lo != e.lo || edges[i + 1].hi != e.hi) continue;
    const uint32_t f = e.face, g = edges[i + 1].face;
    ++i;
    adj[f].push_back(g), adj[g].push_back(f);
    const Vec2d d = uv[e.lo] - uv[e.hi];
    const double len = std::sqrt(d.x * d.x + d.y * d.y);
    const int b0 = bin(std::min(t[f], t[g])), b1 = bin(std::max(t[f], t[g]));
    for (int b = b0; b < b1; ++b) cost[b] += len;
  }
  // k pieces of aspect about max_aspect / 2; each cut at the cheapest bin within a quarter of a
  // piece of its even position.
  const double lo = std::min(rect.along, rect.across), hi = std::max(rect.along, rect.across);
  const int k = std::max(2, int(std::ceil(hi / lo / std::max(1.0, 0.5 * max_aspect))));
  std::vector<double> cuts;
  for (int j = 1; j < k; ++j) {
    const int centre = int(double(j) / k * kBins), window = std::max(1, kBins / (4 * k));
    int best = centre;
    for (int b = std::max(1, centre - window); b <= std::min(kBins - 1, centre + window); ++b)
      if (cost[b] < cost[best]) best = b;
    cuts.push_back(t0 + (best + 1) * span / kBins);
  }
  std::vector<uint32_t> slab(nf);
  for (size_t f = 0; f < nf; ++f)
    slab[f] = uint32_t(std::upper_bound(cuts.begin(), cuts.end(), t[f]) - cuts.begin());
  // Connected parts of each slab become the pieces.
  const uint32_t none = std::numeric_limits<uint32_t>::max();
  std::fill(label.begin(), label.end(), none);
  uint32_t n = 0;
  std::vector<uint32_t> stack;
  for (uint32_t f = 0; f < nf; ++f) {
    if (label[f] != none) continue;
    label[f] = n;
    stack = {f};
    while (!stack.empty()) {
      const uint32_t g = stack.back();
      stack.pop_back();
      for (uint32_t h : adj[g])
        if (label[h] == none && slab[h] == slab[f]) label[h] = n, stack.push_back(h);
    }
    ++n;
  }
  *pieces = n;
  return label;
}

namespace {

// Conservative column profile of triangles under `tr`: for every texel column, the range of rows
// whose squares touch a triangle. Then dilated by `pad` texels.
Item rasterize(const std::vector<Vec2d>& uv, const std::vector<Tri>& tris, double density, double angle, int pad) {
  Item item;
  Transform& tr = item.transform;
  tr.c = density * std::cos(angle), tr.s = density * std::sin(angle);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (Vec2d p : uv) {
    const Vec2d q = tr.apply(p);
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  }
  // Integer-aligned so the raw mask starts at column/row `pad`.
  tr.tx = pad - std::floor(x0), tr.ty = pad - std::floor(y0);
  const int raw_w = int(std::floor(x1) - std::floor(x0)) + 1;
  const int raw_h = int(std::floor(y1) - std::floor(y0)) + 1;
  std::vector<int> lo(raw_w + 2 * pad, kEmpty), hi(raw_w + 2 * pad, -kEmpty);
  constexpr double eps = 1e-7;
  for (const Tri& t : tris) {
    Vec2d v[3];
    for (int k = 0; k < 3; ++k) v[k] = tr.apply(uv[t[k]]);
    const double minx = std::min({v[0].x, v[1].x, v[2].x}), maxx = std::max({v[0].x, v[1].x, v[2].x});
    const int c0 = int(std::floor(minx - eps)), c1 = int(std::floor(maxx + eps));
    for (int col = c0; col <= c1; ++col) {
      const double a = col - eps, b = col + 1 + eps;
      double ylo = 1e300, yhi = -1e300;
      for (int k = 0; k < 3; ++k) {
        const Vec2d p = v[k], q = v[(k + 1) % 3];
        if (p.x >= a && p.x <= b) ylo = std::min(ylo, p.y), yhi = std::max(yhi, p.y);
        if (p.x == q.x) continue;
        for (double X : {a, b}) {
          if ((X - p.x) * (X - q.x) > 0) continue;
          const double y = p.y + (X - p.x) * (q.y - p.y) / (q.x - p.x);
          ylo = std::min(ylo, y), yhi = std::max(yhi, y);
        }
      }
      if (ylo > yhi) continue;
      const int ci = std::clamp(col, 0, int(lo.size()) - 1);
      const int r0 = int(std::floor(ylo - eps)), r1 = int(std::floor(yhi + eps));
      lo[ci] = std::min(lo[ci], r0);
      hi[ci] = std::max(hi[ci], r1);
    }
  }
  Profile& pr = item.profile;
  pr.width = raw_w + 2 * pad;
  pr.height = raw_h + 2 * pad;
  pr.bottom.assign(pr.width, kEmpty);
  pr.top.assign(pr.width, kEmpty);
  for (int x = 0; x < pr.width; ++x) {
    if (lo[x] != kEmpty) pr.top[x] = hi[x] + 1;
    for (int d = -pad; d <= pad; ++d) {
      const int xx = x + d;
      if (xx < 0 || xx >= pr.width || lo[xx] == kEmpty) continue;
      pr.bottom[x] = std::min(pr.bottom[x], std::max(0, lo[xx] - pad));
    }
  }
  return item;
}

struct Spot {
  int x = 0, y = 0;
  double score = std::numeric_limits<double>::infinity();
};

// Best place of a profile over a horizon of width W and height limit H (raw top <= H). The score
// is 3 x the height the chart's top reaches times its width, plus the area wasted below it.
// `prefix` holds prefix sums of the horizon; columns of a profile are contiguous (charts are
// connected and dilated), so the wasted area is a window sum.
Spot best_spot(const Profile& p, const std::vector<int>& horizon, const std::vector<int64_t>& prefix, int H,
               std::vector<int>& y) {
  const int W = int(horizon.size());
  Spot best;
  if (p.width > W) return best;
  int max_top = 0, first = p.width, last = -1;
  int64_t bottom_sum = 0;
  for (int x = 0; x < p.width; ++x) {
    if (p.top[x] != kEmpty) max_top = std::max(max_top, p.top[x]);
    if (p.bottom[x] != kEmpty) first = std::min(first, x), last = x, bottom_sum += p.bottom[x];
  }
  if (last < 0) return best;
  const int n = W - p.width + 1;
  y.assign(n, 0);
  for (int dx = first; dx <= last; ++dx) {
    const int b = p.bottom[dx];
    if (b == kEmpty) continue;
    const int* h = horizon.data() + dx;
    int* yy = y.data();
    for (int X = 0; X < n; ++X) yy[X] = std::max(yy[X], h[X] - b);
  }
  const int cols = last - first + 1;
  for (int X = 0; X < n; ++X) {
    const int Y = y[X];
    if (Y + max_top > H) continue;
    const int64_t under = prefix[X + last + 1] - prefix[X + first];
    const double waste = double(int64_t(Y) * cols + bottom_sum - under);
    const double score = 3.0 * double(Y + max_top) * p.width + waste;  // weight 3: measured best of 0.1..100
    if (score < best.score) best = {X, Y, score};
  }
  return best;
}

void raise_horizon(const Profile& p, Spot s, std::vector<int>& horizon, std::vector<int64_t>& prefix) {
  for (int dx = 0; dx < p.width; ++dx)
    if (p.top[dx] != kEmpty) horizon[s.x + dx] = std::max(horizon[s.x + dx], s.y + p.top[dx]);
  for (size_t x = size_t(s.x); x < horizon.size(); ++x) prefix[x + 1] = prefix[x] + horizon[x];
}

struct Attempt {
  bool fits = false;
  int height = 0;  // highest horizon in the last atlas
  uint32_t atlases = 0;
  std::vector<uint32_t> atlas;
  std::vector<Transform> transform;  // local -> atlas texel
};

struct Placed {
  uint32_t atlas = 0;
  int rotation = 0, x = 0, y = 0;
};

// Places items (each with its candidate rotations) in `order` into atlases of width W and height
// H, opening a new atlas when one is full (up to max_atlases). False when they do not fit.
bool place_items(const std::vector<std::vector<Item>>& items, const std::vector<uint32_t>& order, int W, int H,
                 uint32_t max_atlases, std::vector<Placed>& out, uint32_t& atlases, int& height) {
  out.assign(items.size(), {});
  std::vector<int> horizon(W, 0), scratch;
  std::vector<int64_t> prefix(W + 1, 0);
  atlases = 1;
  height = 0;
  auto place = [&](uint32_t i, Spot& best, int& best_r) {
    for (int r = 0; r < int(items[i].size()); ++r) {
      const Spot s = best_spot(items[i][r].profile, horizon, prefix, H, scratch);
      if (s.score < best.score) best = s, best_r = r;
    }
  };
  for (uint32_t i : order) {
    Spot best;
    int best_r = 0;
    place(i, best, best_r);
    if (!std::isfinite(best.score)) {
      if (atlases >= max_atlases) return false;
      ++atlases;
      std::fill(horizon.begin(), horizon.end(), 0);
      std::fill(prefix.begin(), prefix.end(), 0);
      place(i, best, best_r);
      if (!std::isfinite(best.score)) return false;  // one item larger than an atlas
    }
    raise_horizon(items[i][best_r].profile, best, horizon, prefix);
    out[i] = {atlases - 1, best_r, best.x, best.y};
  }
  height = *std::max_element(horizon.begin(), horizon.end());
  return true;
}

// ---- Bottom-left packing on real texel masks (one strip of width W) --------------------------
//
// Each chart (at each rotation) is rasterized row by row into a raw mask and a mask dilated by the
// padding, both kept as runs of texels per row. The atlas keeps its raw occupancy as bit rows and,
// per row, the longest free run. A chart goes to the lowest row (then the leftmost column) where
// its dilated runs miss every occupied texel: rows whose longest free run is shorter than the
// chart's widest run there are skipped at once, and a collision moves the chart right past the
// occupied texel it hit, so every test either succeeds or skips ahead.

struct Run {
  int row, x, len;
};

struct MaskItem {
  int width = 0, height = 0;  // dilated extent
  int raw_top = 0;            // highest raw row + 1
  Transform transform;        // local -> item texel coordinates
  std::vector<Run> raw, dilated;
  std::vector<int> row_max;   // per row, the longest dilated run (0 = none)
  std::vector<int> check;     // rows in the order the free-run filter tests them (longest first)
  size_t widest = 0;          // index of the longest dilated run
};

void set_range(uint64_t* row, int a, int b) {  // texels a .. b-1
  if (a >= b) return;
  const int wa = a >> 6, wb = (b - 1) >> 6;
  const uint64_t first = ~uint64_t(0) << (a & 63), last = ~uint64_t(0) >> (63 - ((b - 1) & 63));
  if (wa == wb) {
    row[wa] |= first & last;
    return;
  }
  row[wa] |= first;
  for (int w = wa + 1; w < wb; ++w) row[w] = ~uint64_t(0);
  row[wb] |= last;
}

// Highest set texel in a .. b-1 of `row`, or -1.
int last_set(const uint64_t* row, int a, int b) {
  if (a >= b) return -1;
  const int wa = a >> 6, wb = (b - 1) >> 6;
  for (int w = wb; w >= wa; --w) {
    uint64_t v = row[w];
    if (w == wb) v &= ~uint64_t(0) >> (63 - ((b - 1) & 63));
    if (w == wa) v &= ~uint64_t(0) << (a & 63);
    if (v) return 64 * w + 63 - std::countl_zero(v);
  }
  return -1;
}

void mask_runs(const BitMask& m, std::vector<Run>& out) {
  out.clear();
  for (int y = 0; y < m.height; ++y) {
    const uint64_t* r = m.row(y);
    int x = 0;
    while (x < m.width) {
      // next set texel at or after x
      int w = x >> 6;
      uint64_t v = r[w] & (~uint64_t(0) << (x & 63));
      while (!v && ++w < m.words) v = r[w];
      if (!v) break;
      const int a = 64 * w + std::countr_zero(v);
      // next clear texel after a
      w = a >> 6;
      v = ~r[w] & (~uint64_t(0) << (a & 63));
      while (!v && ++w < m.words) v = ~r[w];
      const int b = v ? std::min(m.width, 64 * w + std::countr_zero(v)) : m.width;
      out.push_back({y, a, b - a});
      x = b;
    }
  }
}

// Conservative raster, row by row: a texel is taken when its square touches a triangle.
MaskItem rasterize_runs(const std::vector<Vec2d>& uv, const std::vector<Tri>& tris, double density, double angle,
                        int pad) {
  MaskItem item;
  Transform& tr = item.transform;
  tr.c = density * std::cos(angle), tr.s = density * std::sin(angle);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (Vec2d p : uv) {
    const Vec2d q = tr.apply(p);
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  }
  tr.tx = pad - std::floor(x0), tr.ty = pad - std::floor(y0);
  const int raw_w = int(std::floor(x1) - std::floor(x0)) + 1;
  const int raw_h = int(std::floor(y1) - std::floor(y0)) + 1;
  BitMask raw;
  raw.resize(raw_w + 2 * pad, raw_h + 2 * pad);
  constexpr double eps = 1e-7;
  for (const Tri& t : tris) {
    Vec2d v[3];
    for (int k = 0; k < 3; ++k) v[k] = tr.apply(uv[t[k]]);
    const double miny = std::min({v[0].y, v[1].y, v[2].y}), maxy = std::max({v[0].y, v[1].y, v[2].y});
    const int r0 = std::max(0, int(std::floor(miny - eps))), r1 = std::min(raw.height - 1, int(std::floor(maxy + eps)));
    for (int row = r0; row <= r1; ++row) {
      const double a = row - eps, b = row + 1 + eps;
      double xlo = 1e300, xhi = -1e300;
      for (int k = 0; k < 3; ++k) {
        const Vec2d p = v[k], q = v[(k + 1) % 3];
        if (p.y >= a && p.y <= b) xlo = std::min(xlo, p.x), xhi = std::max(xhi, p.x);
        if (p.y == q.y) continue;
        for (double Y : {a, b}) {
          if ((Y - p.y) * (Y - q.y) > 0) continue;
          const double x = p.x + (Y - p.y) * (q.x - p.x) / (q.y - p.y);
          xlo = std::min(xlo, x), xhi = std::max(xhi, x);
        }
      }
      if (xlo > xhi) continue;
      const int c0 = std::max(0, int(std::floor(xlo - eps))), c1 = std::min(raw.width - 1, int(std::floor(xhi + eps)));
      set_range(raw.row(row), c0, c1 + 1);
    }
  }
  item.width = raw.width, item.height = raw.height;
  mask_runs(raw, item.raw);
  for (const Run& r : item.raw) item.raw_top = std::max(item.raw_top, r.row + 1);
  mask_runs(dilate(raw, pad), item.dilated);
  item.row_max.assign(item.height, 0);
  for (size_t k = 0; k < item.dilated.size(); ++k) {
    const Run& r = item.dilated[k];
    item.row_max[r.row] = std::max(item.row_max[r.row], r.len);
    if (r.len > item.dilated[item.widest].len) item.widest = k;
  }
  for (int y = 0; y < item.height; ++y)
    if (item.row_max[y] > 0) item.check.push_back(y);
  std::stable_sort(item.check.begin(), item.check.end(),
                   [&](int a, int b) { return item.row_max[a] > item.row_max[b]; });
  return item;
}

// Bit x of `out` is set when texels x .. x+len-1 of `row` (W texels) are all clear.
void free_starts(const uint64_t* row, int words, int W, int len, std::vector<uint64_t>& out, std::vector<uint64_t>& tmp) {
  out.resize(words);
  for (int k = 0; k < words; ++k) out[k] = ~row[k];
  if (W % 64) out[words - 1] &= (uint64_t(1) << (W % 64)) - 1;
  tmp.resize(words);
  auto and_shifted = [&](int sh) {  // out &= out >> sh (towards lower bits)
    const int ws = sh >> 6, bs = sh & 63;
    for (int k = 0; k < words; ++k) {
      const int i = k + ws;
      uint64_t v = i < words ? out[i] >> bs : 0;
      if (bs && i + 1 < words) v |= out[i + 1] << (64 - bs);
      tmp[k] = v;
    }
    for (int k = 0; k < words; ++k) out[k] &= tmp[k];
  };
  int have = 1;
  while (have * 2 <= len) and_shifted(have), have *= 2;
  if (have < len) and_shifted(len - have);
}

// Lowest set bit at or after x, or -1.
int next_set(const uint64_t* bits, int words, int x) {
  if (x < 0) x = 0;
  int w = x >> 6;
  if (w >= words) return -1;
  uint64_t v = bits[w] & (~uint64_t(0) << (x & 63));
  while (!v && ++w < words) v = bits[w];
  return v ? 64 * w + std::countr_zero(v) : -1;
}

// The item turned by 180 degrees: the texel lattice maps onto itself, so this is the raster of
// the turned chart.
MaskItem turned_half(const MaskItem& a) {
  MaskItem b;
  b.width = a.width, b.height = a.height;
  const Transform& t = a.transform;
  b.transform = {-t.c, -t.s, double(a.width) - t.tx, double(a.height) - t.ty};
  auto flip = [&](const std::vector<Run>& in, std::vector<Run>& out) {
    out.resize(in.size());
    for (size_t k = 0; k < in.size(); ++k) {
      const Run& r = in[in.size() - 1 - k];  // rows stay sorted ascending, runs left to right
      out[k] = {a.height - 1 - r.row, a.width - r.x - r.len, r.len};
    }
  };
  flip(a.raw, b.raw);
  flip(a.dilated, b.dilated);
  for (const Run& r : b.raw) b.raw_top = std::max(b.raw_top, r.row + 1);
  b.row_max.assign(a.height, 0);
  for (int y = 0; y < a.height; ++y) b.row_max[y] = a.row_max[a.height - 1 - y];
  b.check.resize(a.check.size());
  for (size_t k = 0; k < a.check.size(); ++k) b.check[k] = a.height - 1 - a.check[k];
  b.widest = a.dilated.size() - 1 - a.widest;
  return b;
}

// Longest run of clear texels among the first W of `row`.
int longest_free(const uint64_t* row, int words, int W) {
  int best = 0, x = 0;
  while (x < W) {
    int w = x >> 6;
    uint64_t v = row[w] & (~uint64_t(0) << (x & 63));
    while (!v && ++w < words) v = row[w];
    const int a = v ? std::min(W, 64 * w + std::countr_zero(v)) : W;
    best = std::max(best, a - x);
    if (a >= W) break;
    w = a >> 6;
    v = ~row[w] & (~uint64_t(0) << (a & 63));
    while (!v && ++w < words) v = ~row[w];
    x = v ? 64 * w + std::countr_zero(v) : W;
  }
  return best;
}

// The same contract as place_items for one strip of width W: false when the raw tops exceed H.
bool place_items_masks(const std::vector<std::vector<MaskItem>>& items, const std::vector<uint32_t>& order, int W,
                       int H, std::vector<Placed>& out, int& height) {
  out.assign(items.size(), {});
  const int words = (W + 63) / 64;
  int min_run = W;  // the shortest widest run of any chart at any rotation
  for (const auto& rotations : items)
    for (const MaskItem& it : rotations)
      for (int len : it.row_max)
        if (len > 0) min_run = std::min(min_run, len);
  std::vector<uint64_t> occ;       // raw occupancy, `rows` rows of `words` words
  std::vector<int> free_run;       // per row, the longest free run
  std::vector<uint64_t> starts, tmp;
  int first_open = 0;  // rows below have no free run as long as the narrowest possible chart
  int rows = 0;
  height = 0;
  for (uint32_t i : order) {
    long best_top = std::numeric_limits<long>::max();
    int best_r = -1, bx = 0, by = 0;
    for (int r = 0; r < int(items[i].size()); ++r) {
      const MaskItem& it = items[i][r];
      if (it.width > W || it.dilated.empty()) continue;
      const long y_end = std::min<long>(rows, best_top - it.height - 1);  // y = rows always fits at x = 0
      if (y_end < first_open) continue;
      size_t k0 = 0;  // the run that collided last: tested first
      // Leftmost x where the chart fits with its bottom at row y, or -1.
      auto leftmost = [&](long y) {
        for (int rr : it.check) {
          const long row = y + rr;
          if (row < rows && free_run[row] < it.row_max[rr]) return -1;
        }
        // Candidate columns: where the widest run's row has that many free texels (bit-parallel).
        const Run& wide = it.dilated[it.widest];
        const long wrow = y + wide.row;
        const bool filter = wrow < rows;
        if (filter) free_starts(occ.data() + size_t(wrow) * words, words, W, wide.len, starts, tmp);
        int x = 0;
        size_t k = k0, passed = 0;
        const size_t n = it.dilated.size();
        while (x + it.width <= W) {
          if (passed == 0 && filter) {
            const int p = next_set(starts.data(), words, x + wide.x);
            if (p < 0) return -1;
            x = p - wide.x;
            if (x + it.width > W) return -1;
          }
          const Run& s = it.dilated[k];
          const long row = y + s.row;
          const int b = row < rows ? last_set(occ.data() + size_t(row) * words, x + s.x, x + s.x + s.len) : -1;
          if (b >= 0) {
            x = b - s.x + 1, passed = 0, k0 = k;
            continue;
          }
          if (++passed == n) return x;
          k = k + 1 == n ? 0 : k + 1;
        }
        return -1;
      };
      // Rows on a grid of about 1/kRowStep of the chart's height, then the rows below the hit.
      const long step = std::max(1, std::min(it.width, it.height) / kRowStep);
      for (long y = first_open; y <= y_end + step - 1; y += step) {
        const long yc = std::min(y, y_end);
        int x = leftmost(yc);
        if (x < 0) continue;
        long yy = yc;
        for (long y2 = std::max<long>(first_open, yc - step + 1); y2 < yc; ++y2) {
          const int x2 = leftmost(y2);
          if (x2 >= 0) {
            x = x2, yy = y2;
            break;
          }
        }
        if (yy + it.height < best_top) best_top = yy + it.height, best_r = r, bx = x, by = int(yy);
        break;
      }
    }
    if (best_r < 0) return false;  // wider than the strip
    const MaskItem& it = items[i][best_r];
    if (by + it.raw_top > rows) {
      const int new_rows = by + it.raw_top;
      occ.resize(size_t(new_rows) * words, 0);
      free_run.resize(new_rows, W);
      rows = new_rows;
    }
    int last_row = -1;
    for (const Run& s : it.raw) {
      uint64_t* row = occ.data() + size_t(by + s.row) * words;
      set_range(row, bx + s.x, bx + s.x + s.len);
      if (s.row != last_row) {
        if (last_row >= 0) free_run[by + last_row] = longest_free(occ.data() + size_t(by + last_row) * words, words, W);
        last_row = s.row;
      }
    }
    if (last_row >= 0) free_run[by + last_row] = longest_free(occ.data() + size_t(by + last_row) * words, words, W);
    height = std::max(height, by + it.raw_top);
    out[i] = {0, best_r, bx, by};
    while (first_open < rows && free_run[first_open] < min_run) ++first_open;
  }
  return height <= H;
}

// One strip packing on real masks at a fixed density (the single-atlas density search).
Attempt pack_masks_at(const std::vector<PackChart>& charts, const std::vector<double>& base_angle,
                      const std::vector<double>& area, const PackOptions& o, double density) {
  const int R = int(o.resolution), pad = int(o.padding);
  const size_t n = charts.size();
  const int rotations = o.rotate ? 4 : 1;
  std::vector<std::vector<MaskItem>> items(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    for (int r = 0; r < std::min(rotations, 2); ++r)
      items[i].push_back(rasterize_runs(*charts[i].uv, *charts[i].triangles, density,
                                        base_angle[i] + r * std::numbers::pi / 2, pad));
    for (int r = 2; r < rotations; ++r) items[i].push_back(turned_half(items[i][r - 2]));
    if (rotations == 4 && n <= kEightCharts) {  // few charts: also the 4 diagonal orientations
      for (int r = 0; r < 2; ++r)
        items[i].push_back(rasterize_runs(*charts[i].uv, *charts[i].triangles, density,
                                          base_angle[i] + std::numbers::pi / 4 + r * std::numbers::pi / 2, pad));
      for (int r = 4; r < 6; ++r) items[i].push_back(turned_half(items[i][r]));
    }
  });
  std::vector<uint32_t> order(n);
  for (uint32_t i = 0; i < n; ++i) order[i] = i;
  auto extent = [&](uint32_t i) { return std::max(items[i][0].width, items[i][0].height); };
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return extent(a) != extent(b) ? extent(a) > extent(b) : area[a] > area[b];
  });
  Attempt at;
  at.atlas.assign(n, 0);
  at.transform.resize(n);
  std::vector<Placed> placed;
  at.atlases = 1;
  const bool ok = place_items_masks(items, order, R, std::numeric_limits<int>::max() / 2, placed, at.height);
  if (!ok) {
    at.height = std::numeric_limits<int>::max() / 2;
    return at;
  }
  for (size_t i = 0; i < n; ++i) {
    Transform t = items[i][placed[i].rotation].transform;
    t.tx += placed[i].x, t.ty += placed[i].y;
    at.transform[i] = t;
  }
  at.fits = at.height <= R;
  return at;
}

std::vector<uint32_t> largest_first(const std::vector<std::vector<Item>>& items, const std::vector<double>& area) {
  std::vector<uint32_t> order(items.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  auto extent = [&](uint32_t i) { return std::max(items[i][0].profile.width, items[i][0].profile.height); };
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return extent(a) != extent(b) ? extent(a) > extent(b) : area[a] > area[b];
  });
  return order;
}

// The charts of one block packed into a strip of their own, as one item: its profile is the
// union of the charts' profiles at their places.
Item block_item(const std::vector<std::vector<Item>>& items, const std::vector<uint32_t>& members,
                const std::vector<double>& area, double density, std::vector<Placed>& placed) {
  std::vector<std::vector<Item>> sub;
  std::vector<double> sub_area;
  double texels = 0;
  int min_width = 1;
  for (uint32_t i : members) {
    sub.push_back(items[i]);
    sub_area.push_back(area[i]);
    int w = std::numeric_limits<int>::max();
    for (const Item& it : items[i]) w = std::min(w, it.profile.width);
    min_width = std::max(min_width, w);
    texels += area[i] * density * density + 4.0 * std::sqrt(area[i]) * density;  // area + padding ring
  }
  const int W = std::max(min_width, int(std::ceil(std::sqrt(texels / 0.6))));
  uint32_t atlases = 0;
  int height = 0;
  place_items(sub, largest_first(sub, sub_area), W, std::numeric_limits<int>::max() / 2, 1, placed, atlases, height);
  Item block;
  block.profile.width = W;
  block.profile.bottom.assign(W, kEmpty);
  block.profile.top.assign(W, kEmpty);
  for (size_t k = 0; k < sub.size(); ++k) {
    const Profile& p = sub[k][placed[k].rotation].profile;
    block.profile.height = std::max(block.profile.height, placed[k].y + p.height);
    for (int x = 0; x < p.width; ++x) {
      const int X = placed[k].x + x;
      if (p.bottom[x] != kEmpty) block.profile.bottom[X] = std::min(block.profile.bottom[X], placed[k].y + p.bottom[x]);
      if (p.top[x] != kEmpty)
        block.profile.top[X] = block.profile.top[X] == kEmpty ? placed[k].y + p.top[x] : std::max(block.profile.top[X], placed[k].y + p.top[x]);
    }
  }
  return block;
}

// One packing at a fixed density. With `strip`, a single atlas of unlimited height (to measure
// how high the charts stack); otherwise atlases of o.resolution^2. With `by_block`, the charts of
// each block are first packed together and the blocks are packed as units.
Attempt pack_at(const std::vector<PackChart>& charts, const std::vector<double>& base_angle,
                const std::vector<double>& area, const PackOptions& o, double density, bool strip, bool by_block) {
  const int R = int(o.resolution), pad = int(o.padding);
  const int H = strip ? std::numeric_limits<int>::max() / 2 : R;
  const uint32_t max_atlases = strip ? 1 : o.max_atlases;
  const size_t n = charts.size();
  const int rotations = o.rotate ? 4 : 1;
  std::vector<std::vector<Item>> items(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    for (int r = 0; r < rotations; ++r)
      items[i].push_back(rasterize(*charts[i].uv, *charts[i].triangles, density, base_angle[i] + r * std::numbers::pi / 2,
                                   pad));
  });
  Attempt at;
  at.atlas.assign(n, 0);
  at.transform.resize(n);
  std::vector<Placed> placed;
  if (!by_block) {
    const auto order = largest_first(items, area);
    if (!place_items(items, order, R, H, max_atlases, placed, at.atlases, at.height)) return at;
    for (size_t i = 0; i < n; ++i) {
      Transform t = items[i][placed[i].rotation].transform;
      t.tx += placed[i].x, t.ty += placed[i].y;
      at.transform[i] = t, at.atlas[i] = placed[i].atlas;
    }
  } else {
    std::map<uint32_t, std::vector<uint32_t>> members;
    for (uint32_t i = 0; i < n; ++i) members[charts[i].block].push_back(i);
    std::vector<std::vector<Item>> blocks;
    std::vector<std::vector<Placed>> inner;
    std::vector<double> block_area;
    for (const auto& [block, list] : members) {
      inner.emplace_back();
      blocks.push_back({block_item(items, list, area, density, inner.back())});
      double a = 0;
      for (uint32_t i : list) a += area[i];
      block_area.push_back(a);
    }
    if (!place_items(blocks, largest_first(blocks, block_area), R, H, max_atlases, placed, at.atlases, at.height)) return at;
    size_t b = 0;
    for (const auto& [block, list] : members) {
      for (size_t k = 0; k < list.size(); ++k) {
        const uint32_t i = list[k];
        Transform t = items[i][inner[b][k].rotation].transform;
        t.tx += inner[b][k].x + placed[b].x, t.ty += inner[b][k].y + placed[b].y;
        at.transform[i] = t, at.atlas[i] = placed[b].atlas;
      }
      ++b;
    }
  }
  at.fits = at.height <= R;
  return at;
}

}  // namespace

PackResult pack_charts(std::vector<PackChart>& charts, const PackOptions& o, bool by_block) {
  PackResult result;
  const size_t n = charts.size();
  if (n == 0) return result;
  if (o.resolution < 8) throw Error("atlas resolution must be at least 8 texels");
  std::vector<double> base_angle(n, 0.0), area(n, 0.0);
  double total = 0;
  for (size_t i = 0; i < n; ++i) {
    const MinRect rect = min_area_rect(*charts[i].uv);
    if (o.rotate) base_angle[i] = rect.angle;
    result.max_aspect = std::max(result.max_aspect, rect.aspect());
    for (const Tri& t : *charts[i].triangles) {
      const auto& uv = *charts[i].uv;
      area[i] += 0.5 * std::abs(cross(uv[t[1]] - uv[t[0]], uv[t[2]] - uv[t[0]]));
    }
    total += area[i];
  }
  if (!(total > 0)) total = 1;

  Attempt best;
  double density = o.texel_density;
  const double R = o.resolution;
  if (density > 0) {
    best = pack_at(charts, base_angle, area, o, density, false, by_block);
    if (!best.fits)
      throw Error("the charts do not fit in " + std::to_string(o.max_atlases) + " atlas(es) of " +
                  std::to_string(o.resolution) + "^2 texels at texel density " + std::to_string(density));
  } else if (o.max_atlases == 1) {
    // The stack height of a strip of width R grows like density^2: a few secant steps on
    // sqrt(height) find the largest density whose strip fits in R rows. Charts are placed by
    // their real masks (bottom-left); blocks (segments mode) by the Tetris horizon.
    const bool masks = !by_block && n <= kMaskCharts;
    auto strip_at = [&](double d) {
      return masks ? pack_masks_at(charts, base_angle, area, o, d) : pack_at(charts, base_angle, area, o, d, true, by_block);
    };
    const int passes = masks ? kMaskPasses : 10;
    double s = std::sqrt(0.6 * R * R / total);
    double best_s = 0, fail_s = std::numeric_limits<double>::infinity();
    for (int it = 0; it < passes; ++it) {
      Attempt a = strip_at(s);
      if (a.fits) {
        if (s > best_s) best_s = s, best = std::move(a);
      } else {
        fail_s = std::min(fail_s, s);
      }
      if (best_s > 0 && fail_s < best_s * (masks ? 1.004 : 1.01)) break;
      const double ratio = a.height > 0 ? std::sqrt(R / a.height) : 2.0;
      double next = s * std::clamp(ratio * 0.998, 0.5, 2.0);
      if (!(next > best_s && next < fail_s))  // outside the bracket: bisect it
        next = best_s > 0 && std::isfinite(fail_s) ? std::sqrt(best_s * fail_s) : (best_s > 0 ? best_s * (masks ? 1.03 : 1.05) : s * 0.8);
      if (best_s > 0 && std::abs(next / best_s - 1) < (masks ? 0.002 : 0.003)) break;
      s = next;
    }
    for (int it = 0; best_s == 0; ++it) {  // still nothing fits: shrink until it does
      s *= 0.9;
      Attempt a = strip_at(s);
      if (a.fits) best_s = s, best = std::move(a);
      if (it > 200) throw Error("cannot pack the charts into one atlas");
    }
    density = best_s;
  } else {
    // Several atlases: largest density that fits, by bisection.
    const double texels = R * R * o.max_atlases;
    double hi = std::sqrt(texels / total), lo = hi * 0.5;
    Attempt a;
    while (!(a = pack_at(charts, base_angle, area, o, lo, false, by_block)).fits) {
      hi = lo, lo *= 0.5;
      if (lo < 1e-12 * std::sqrt(texels / total)) throw Error("cannot pack the charts (too many for the atlases)");
    }
    best = std::move(a);
    density = lo;
    for (int it = 0; it < 7; ++it) {
      const double mid = 0.5 * (lo + hi);
      Attempt m = pack_at(charts, base_angle, area, o, mid, false, by_block);
      if (m.fits)
        lo = mid, best = std::move(m), density = mid;
      else
        hi = mid;
    }
  }
  const double inv = 1.0 / o.resolution;
  for (size_t i = 0; i < n; ++i) {
    for (Vec2d& p : *charts[i].uv) {
      const Vec2d q = best.transform[i].apply(p);
      p = {q.x * inv, q.y * inv};
    }
  }
  result.atlases = best.atlases;
  result.texel_density = density;
  result.chart_atlas = std::move(best.atlas);
  result.fill = total * density * density / (R * R * std::max<uint32_t>(1, best.atlases));
  return result;
}

}  // namespace texforge::unwrap_impl
