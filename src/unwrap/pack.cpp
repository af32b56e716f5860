#include "unwrap/pack.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr int kEmpty = std::numeric_limits<int>::max();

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

struct Item {  // one chart at one rotation, or one block
  Profile profile;
  Transform transform;  // local -> item texel coordinates (charts only)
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
      lo[ci] = std::min(lo[ci], int(std::floor(ylo - eps)));
      hi[ci] = std::max(hi[ci], int(std::floor(yhi + eps)));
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

// Best place of a profile over a horizon of width W and height limit H (dilated top <= H).
Spot best_spot(const Profile& p, const std::vector<int>& horizon, int H) {
  const int W = int(horizon.size());
  Spot best;
  if (p.width > W) return best;
  int max_top = 0;
  for (int x = 0; x < p.width; ++x)
    if (p.top[x] != kEmpty) max_top = std::max(max_top, p.top[x]);
  std::vector<int> y(W - p.width + 1, 0);
  for (int dx = 0; dx < p.width; ++dx) {
    if (p.bottom[dx] == kEmpty) continue;
    const int b = p.bottom[dx];
    for (int X = 0; X + p.width <= W; ++X) y[X] = std::max(y[X], horizon[X + dx] - b);
  }
  for (int X = 0; X + p.width <= W; ++X) {
    const int Y = y[X];
    if (Y + max_top > H) continue;  // raw texels inside the atlas; padding may reach its border
    double waste = 0;
    for (int dx = 0; dx < p.width; ++dx)
      if (p.bottom[dx] != kEmpty) waste += Y + p.bottom[dx] - horizon[X + dx];
    const double score = double(Y + max_top) * p.width + waste;
    if (score < best.score) best = {X, Y, score};
  }
  return best;
}

void raise_horizon(const Profile& p, Spot s, std::vector<int>& horizon) {
  for (int dx = 0; dx < p.width; ++dx)
    if (p.top[dx] != kEmpty) horizon[s.x + dx] = std::max(horizon[s.x + dx], s.y + p.top[dx]);
}

struct Attempt {
  bool fits = false;
  uint32_t atlases = 0;
  std::vector<uint32_t> atlas;
  std::vector<Transform> transform;  // local -> atlas texel
};

// One packing at a fixed density.
Attempt pack_at(const std::vector<PackChart>& charts, const std::vector<double>& base_angle,
                const std::vector<double>& area, const PackOptions& o, double density) {
  const int R = int(o.resolution), pad = int(o.padding);
  const size_t n = charts.size();
  const int rotations = o.rotate ? 4 : 1;
  std::vector<std::vector<Item>> items(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    for (int r = 0; r < rotations; ++r)
      items[i].push_back(rasterize(*charts[i].uv, *charts[i].triangles, density, base_angle[i] + r * std::numbers::pi / 2, pad));
  });
  std::vector<uint32_t> order(n);
  for (uint32_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const Profile& pa = items[a][0].profile;
    const Profile& pb = items[b][0].profile;
    return std::max(pa.width, pa.height) != std::max(pb.width, pb.height) ? std::max(pa.width, pa.height) > std::max(pb.width, pb.height)
                                                                         : area[a] > area[b];
  });
  Attempt at;
  at.atlas.assign(n, 0);
  at.transform.resize(n);
  std::vector<int> horizon(R, 0);
  at.atlases = 1;
  for (uint32_t i : order) {
    Spot best;
    int best_r = 0;
    for (int r = 0; r < rotations; ++r) {
      const Spot s = best_spot(items[i][r].profile, horizon, R);
      if (s.score < best.score) best = s, best_r = r;
    }
    if (!std::isfinite(best.score)) {
      if (at.atlases >= o.max_atlases) return at;
      ++at.atlases;
      std::fill(horizon.begin(), horizon.end(), 0);
      for (int r = 0; r < rotations; ++r) {
        const Spot s = best_spot(items[i][r].profile, horizon, R);
        if (s.score < best.score) best = s, best_r = r;
      }
      if (!std::isfinite(best.score)) return at;  // one chart larger than an atlas
    }
    raise_horizon(items[i][best_r].profile, best, horizon);
    Transform t = items[i][best_r].transform;
    t.tx += best.x, t.ty += best.y;
    at.transform[i] = t;
    at.atlas[i] = at.atlases - 1;
  }
  at.fits = true;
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
  if (density > 0) {
    best = pack_at(charts, base_angle, area, o, density);
    if (!best.fits)
      throw Error("the charts do not fit in " + std::to_string(o.max_atlases) + " atlas(es) of " +
                  std::to_string(o.resolution) + "^2 texels at texel density " + std::to_string(density));
  } else {
    // Largest density that fits: bisection between a certain fit and a certain overflow.
    const double texels = double(o.resolution) * o.resolution * o.max_atlases;
    double hi = std::sqrt(texels / total), lo = hi * 0.5;
    Attempt a;
    while (!(a = pack_at(charts, base_angle, area, o, lo)).fits) {
      hi = lo, lo *= 0.5;
      if (lo < 1e-12 * std::sqrt(texels / total)) throw Error("cannot pack the charts (too many for the atlas)");
    }
    best = std::move(a);
    density = lo;
    for (int it = 0; it < 7; ++it) {
      const double mid = 0.5 * (lo + hi);
      Attempt m = pack_at(charts, base_angle, area, o, mid);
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
  (void)by_block;
  return result;
}

}  // namespace texforge::unwrap_impl
