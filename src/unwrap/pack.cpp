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
constexpr size_t kBitmapCharts = 120;  // up to this many charts, refine with 2D masks (slower)
constexpr int kBitmapPasses = 3;       // bitmap packings tried after the Tetris density search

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

// 64 bits of `row` starting at bit `offset` (bits past the row's end read as zero).
uint64_t bits_at(const uint64_t* row, int words, int offset) {
  const int i = offset >> 6, s = offset & 63;
  uint64_t v = i < words ? row[i] >> s : 0;
  if (s && i + 1 < words) v |= row[i + 1] << (64 - s);
  return v;
}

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
  BitMask raw, dilated; // 2D masks (only for the bitmap packer)
};

// Orientation of the minimum-area bounding rectangle of the points' convex hull.
double principal_angle(const std::vector<Vec2d>& pts) {
  std::vector<Vec2d> p = pts;
  std::sort(p.begin(), p.end(), [](Vec2d a, Vec2d b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return 0;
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
  double best_area = std::numeric_limits<double>::infinity(), best = 0;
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
    if (area < best_area) best_area = area, best = -std::atan2(e.y, e.x);
  }
  return best;
}

// Conservative column profile of triangles under `tr`: for every texel column, the range of rows
// whose squares touch a triangle. Then dilated by `pad` texels.
Item rasterize(const std::vector<Vec2d>& uv, const std::vector<Tri>& tris, double density, double angle, int pad,
               bool masks) {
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
  if (masks) item.raw.resize(raw_w + 2 * pad, raw_h + 2 * pad);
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
      if (masks)
        for (int r = std::max(r0, 0); r <= std::min(r1, item.raw.height - 1); ++r) item.raw.set(ci, r);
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
  if (masks) item.dilated = dilate(item.raw, pad);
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

// Bit x of out is set when texels x .. x+len-1 of `row` (W texels) are all free.
void free_runs(const uint64_t* row, int words, int W, int len, std::vector<uint64_t>& out, std::vector<uint64_t>& tmp) {
  out.assign(words, 0);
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

// The same contract as place_items (one strip or atlas), on real 2D masks: each item goes to the
// lowest row (then leftmost column) where its dilated mask misses every placed raw mask, so small
// charts fill the holes and notches of big ones. The Tetris spot over the horizon is always valid
// and bounds the search; positions are scanned on a grid of about 1/8 of the mask's size, then
// refined around the first hit.
bool place_items_bitmap(const std::vector<std::vector<Item>>& items, const std::vector<uint32_t>& order, int W, int H,
                        std::vector<Placed>& out, int& height) {
  out.assign(items.size(), {});
  BitMask occ;
  occ.resize(W, 0);
  std::vector<int> horizon(W, 0), scratch;
  std::vector<int64_t> prefix(W + 1, 0);
  std::vector<uint64_t> runs, runs_tmp;
  auto fits = [&](const BitMask& m, int X, int Y) {
    if (X < 0 || Y < 0 || X + m.width > W) return false;
    for (int r = 0; r < m.height; ++r) {
      const int y = Y + r;
      if (y >= occ.height) return true;
      const uint64_t* a = occ.row(y);
      const uint64_t* b = m.row(r);
      for (int k = 0; k < m.words; ++k)
        if (b[k] && (bits_at(a, occ.words, X + 64 * k) & b[k])) return false;
    }
    return true;
  };
  for (uint32_t i : order) {
    int best_r = -1, bx = 0, by = 0;
    long best_score = std::numeric_limits<long>::max();
    for (int r = 0; r < int(items[i].size()); ++r) {
      const Item& it = items[i][r];
      const BitMask& m = it.dilated;
      const Spot t = best_spot(it.profile, horizon, prefix, H, scratch);
      if (!std::isfinite(t.score)) continue;
      int X = t.x, Y = t.y;
      const int step = std::max(1, std::min(m.width, m.height) / 16);
      bool hit = false;
      // Candidate columns per row: where the first run of the mask's bottom row finds free
      // texels (bit-parallel), then the full test.
      int r0 = 0;
      while (r0 < m.height && std::all_of(m.row(r0), m.row(r0) + m.words, [](uint64_t w) { return w == 0; })) ++r0;
      if (r0 == m.height) continue;
      int a = 0;
      while (!((m.row(r0)[a >> 6] >> (a & 63)) & 1)) ++a;
      int run = 0;
      while (a + run < m.width && ((m.row(r0)[(a + run) >> 6] >> ((a + run) & 63)) & 1)) ++run;
      for (int y = 0; y < t.y && !hit; y += step) {
        if (long(y) + m.height >= best_score) break;
        if (y + r0 >= occ.height) {  // above everything placed
          X = 0, Y = y, hit = fits(m, 0, y);
          if (hit) break;
          continue;
        }
        free_runs(occ.row(y + r0), occ.words, W, run, runs, runs_tmp);
        for (int k = 0; k < occ.words && !hit; ++k) {
          for (uint64_t bitsk = runs[k]; bitsk; bitsk &= bitsk - 1) {
            const int x = 64 * k + std::countr_zero(bitsk) - a;
            if (x < 0) continue;
            if (x + m.width > W) break;
            if (step > 1 && x % step) continue;
            if (fits(m, x, y)) {
              X = x, Y = y, hit = true;
              break;
            }
          }
        }
      }
      if (hit && step > 1) {  // refine: lowest, then leftmost, valid position near the hit
        const int x0 = X, y0 = Y;
        for (int y = std::max(0, y0 - step + 1); y <= y0; ++y) {
          bool found = false;
          for (int x = std::max(0, x0 - step + 1); x <= x0 + step - 1; ++x)
            if (fits(m, x, y)) {
              X = x, Y = y, found = true;
              break;
            }
          if (found) break;
        }
      }
      const long score = long(Y) + m.height;
      if (score < best_score) best_score = score, best_r = r, bx = X, by = Y;
    }
    if (best_r < 0) return false;
    const Item& it = items[i][best_r];
    const BitMask& raw = it.raw;
    if (by + raw.height > occ.height) {
      occ.bits.resize(size_t(occ.words) * (by + raw.height), 0);
      occ.height = by + raw.height;
    }
    for (int y = 0; y < raw.height; ++y) {
      uint64_t* a = occ.row(by + y);
      const uint64_t* b = raw.row(y);
      for (int k = 0; k < raw.words; ++k) {
        if (!b[k]) continue;
        const int off = bx + 64 * k, w = off >> 6, sft = off & 63;
        a[w] |= b[k] << sft;
        if (sft && w + 1 < occ.words) a[w + 1] |= b[k] >> (64 - sft);
      }
    }
    raise_horizon(it.profile, {bx, by, 0}, horizon, prefix);
    out[i] = {0, best_r, bx, by};
  }
  height = *std::max_element(horizon.begin(), horizon.end());
  return height <= H;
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
                const std::vector<double>& area, const PackOptions& o, double density, bool strip, bool by_block,
                bool use_bitmap = false) {
  const int R = int(o.resolution), pad = int(o.padding);
  const int H = strip ? std::numeric_limits<int>::max() / 2 : R;
  const uint32_t max_atlases = strip ? 1 : o.max_atlases;
  const size_t n = charts.size();
  const int rotations = o.rotate ? 4 : 1;
  std::vector<std::vector<Item>> items(n);
  // Few charts: real-shape bitmap placement (strip packing only); many: the Tetris horizon.
  const bool bitmap = use_bitmap && !by_block && strip;
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    for (int r = 0; r < rotations; ++r)
      items[i].push_back(rasterize(*charts[i].uv, *charts[i].triangles, density, base_angle[i] + r * std::numbers::pi / 2,
                                   pad, bitmap));
  });
  Attempt at;
  at.atlas.assign(n, 0);
  at.transform.resize(n);
  std::vector<Placed> placed;
  if (!by_block) {
    const auto order = largest_first(items, area);
    bool ok;
    if (bitmap) {
      at.atlases = 1;
      ok = place_items_bitmap(items, order, R, H, placed, at.height);
    } else {
      ok = place_items(items, order, R, H, max_atlases, placed, at.atlases, at.height);
    }
    if (!ok) return at;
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
    if (o.rotate) base_angle[i] = principal_angle(*charts[i].uv);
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
    // sqrt(height) find the largest density whose strip fits in R rows.
    double s = std::sqrt(0.6 * R * R / total);
    double best_s = 0, fail_s = std::numeric_limits<double>::infinity();
    for (int it = 0; it < 10; ++it) {
      Attempt a = pack_at(charts, base_angle, area, o, s, true, by_block);
      if (a.fits) {
        if (s > best_s) best_s = s, best = std::move(a);
      } else {
        fail_s = std::min(fail_s, s);
      }
      if (best_s > 0 && fail_s < best_s * 1.01) break;
      const double ratio = a.height > 0 ? std::sqrt(R / a.height) : 2.0;
      double next = s * std::clamp(ratio * 0.998, 0.5, 2.0);
      if (!(next > best_s && next < fail_s))  // outside the bracket: bisect it
        next = best_s > 0 && std::isfinite(fail_s) ? std::sqrt(best_s * fail_s) : (best_s > 0 ? best_s * 1.05 : s * 0.8);
      if (best_s > 0 && std::abs(next / best_s - 1) < 0.003) break;
      s = next;
    }
    for (int it = 0; best_s == 0; ++it) {  // still nothing fits: shrink until it does
      s *= 0.9;
      Attempt a = pack_at(charts, base_angle, area, o, s, true, by_block);
      if (a.fits) best_s = s, best = std::move(a);
      if (it > 200) throw Error("cannot pack the charts into one atlas");
    }
    // Few charts: the real-shape bitmap packer fits them denser than the Tetris horizon; grow the
    // density from the Tetris result while it still fits (it is slower, so only a few passes).
    if (!by_block && n <= kBitmapCharts) {
      double lo = 0, hi = std::numeric_limits<double>::infinity(), t = best_s;
      for (int it = 0; it < kBitmapPasses; ++it) {
        Attempt a = pack_at(charts, base_angle, area, o, t, true, by_block, true);
        if (a.fits) {
          lo = t;
          if (t >= best_s) best_s = t, best = std::move(a);
        } else {
          hi = t;
        }
        double next = a.height > 0 ? t * std::sqrt(double(R) / a.height) * 0.995 : t;
        if (!(next > lo && next < hi)) next = std::isfinite(hi) ? std::sqrt(std::max(lo, best_s) * hi) : lo * 1.03;
        if (std::abs(next / t - 1) < 0.003) break;
        t = next;
      }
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
  return result;
}

}  // namespace texforge::unwrap_impl
