// measure_distortion: the distortion and packing report of a UV layout, with the definitions of
// ../shared/tools/uvmetrics.py (its docstring is the specification; the e2e test
// tests/e2e/stats_uvmetrics.sh compares the two on real meshes).
//
// Steps: UV charts (faces joined through shared UV index pairs) -> per-triangle measures (areas,
// corner angle errors, Sander stretch at unit UV scale) -> per-group sums (whole mesh, each chart)
// -> overlap/coverage raster -> seam ratio over the welded 3D edges.
//
// Deviations, all documented in unwrap.hpp or here:
// - Per-chart reports group faces by Mesh::face_chart when it is set (the unwrapper's charts);
//   the mesh-level numbers (chart_count, flipped, mirrored_faces, the overlap "same chart" rule)
//   always use the UV-connected components, exactly as uvmetrics does.
// - Triangles with a non-finite UV corner count as UV-degenerate and are excluded everywhere
//   (uvmetrics would print NaN); uv_in_unit_square is false for them.
// Determinism: TBB only fills per-triangle arrays and per-band texel states; every floating-point
// sum is serial in face order and the raster result does not depend on the order of hits.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge::unwrap_impl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRelativeDegenerate = 1e-12;  // uvmetrics: |A| <= 1e-12 * total area

// Face labels 0..count-1.
struct Labels {
  std::vector<uint32_t> of_face;
  uint32_t count = 0;
};

class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<uint32_t> parent_;
};

// Stable counting sort of items 0..key.size()-1 by key (< key_count): items of key k are
// order[offsets[k] .. offsets[k+1]).
void bucket_by_key(const std::vector<uint32_t>& key, size_t key_count, std::vector<uint32_t>& offsets,
                   std::vector<uint32_t>& order) {
  offsets.assign(key_count + 1, 0);
  for (uint32_t k : key) ++offsets[k + 1];
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  order.resize(key.size());
  std::vector<uint32_t> next(offsets.begin(), offsets.end() - 1);
  for (uint32_t i = 0; i < key.size(); ++i) order[next[key[i]]++] = i;
}

// Relabels union-find roots 0..n-1 in order of each set's first face (scipy's labelling).
Labels labels_from_sets(DisjointSets& sets, size_t faces) {
  Labels out;
  out.of_face.resize(faces);
  std::vector<uint32_t> id(faces, UINT32_MAX);
  for (uint32_t f = 0; f < faces; ++f) {
    const uint32_t r = sets.find(f);
    if (id[r] == UINT32_MAX) id[r] = out.count++;
    out.of_face[f] = id[r];
  }
  return out;
}

// uvmetrics 'charts': faces joined when they share an unordered pair of uv indices.
Labels uv_edge_components(const std::vector<Tri>& uv_index, size_t uv_count) {
  const size_t nf = uv_index.size();
  std::vector<uint32_t> lo(nf * 3), hi(nf * 3);
  for (size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = uv_index[f][k], b = uv_index[f][(k + 1) % 3];
      lo[f * 3 + k] = std::min(a, b);
      hi[f * 3 + k] = std::max(a, b);
    }
  }
  std::vector<uint32_t> offsets, order;
  bucket_by_key(lo, uv_count, offsets, order);
  DisjointSets sets(nf);
  for (size_t k = 0; k < uv_count; ++k) {
    auto* b = order.data() + offsets[k];
    auto* e = order.data() + offsets[k + 1];
    if (e - b < 2) continue;
    std::sort(b, e, [&](uint32_t x, uint32_t y) { return hi[x] < hi[y] || (hi[x] == hi[y] && x < y); });
    for (auto* p = b + 1; p < e; ++p)
      if (hi[*p] == hi[*(p - 1)]) sets.unite(*p / 3, *(p - 1) / 3);
  }
  return labels_from_sets(sets, nf);
}

// Mesh::face_chart values compacted to 0..count-1 in ascending value order; ids[label] = value.
Labels face_chart_groups(const std::vector<int32_t>& face_chart, std::vector<int32_t>& ids) {
  ids = face_chart;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  Labels out;
  out.count = uint32_t(ids.size());
  out.of_face.resize(face_chart.size());
  for (size_t f = 0; f < face_chart.size(); ++f)
    out.of_face[f] = uint32_t(std::lower_bound(ids.begin(), ids.end(), face_chart[f]) - ids.begin());
  return out;
}

// uvmetrics' default weld: one id per bit-identical position (-0 and +0 compare equal, as the
// float64 comparison in numpy does). rep[id] is one original vertex with that position.
std::vector<uint32_t> weld_positions(const std::vector<Vec3f>& p, std::vector<uint32_t>& rep) {
  std::vector<uint32_t> order(p.size());
  std::iota(order.begin(), order.end(), 0u);
  auto less = [&](uint32_t a, uint32_t b) {
    if (p[a].x != p[b].x) return p[a].x < p[b].x;
    if (p[a].y != p[b].y) return p[a].y < p[b].y;
    return p[a].z < p[b].z;
  };
  tbb::parallel_sort(order.begin(), order.end(), less);  // ties are bit-identical: any order is fine
  std::vector<uint32_t> welded(p.size());
  rep.clear();
  for (size_t i = 0; i < order.size(); ++i) {
    if (i == 0 || !(p[order[i]] == p[order[i - 1]])) rep.push_back(order[i]);
    welded[order[i]] = uint32_t(rep.size() - 1);
  }
  return welded;
}

// Seam edges: welded 3D edges used by >= 2 faces whose uses do not all carry the same (oriented)
// uv pair. Returns seam length / total length of all unique welded edges.
double seam_ratio(const Mesh& m) {
  std::vector<uint32_t> rep;
  const std::vector<uint32_t> welded = weld_positions(m.positions, rep);
  const size_t nh = m.triangles.size() * 3;
  std::vector<uint32_t> va(nh), vb(nh), ta(nh), tb(nh);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = welded[m.triangles[f][k]], b = welded[m.triangles[f][(k + 1) % 3]];
      uint32_t s = m.uv.index[f][k], t = m.uv.index[f][(k + 1) % 3];
      if (a > b) std::swap(a, b), std::swap(s, t);
      va[f * 3 + k] = a, vb[f * 3 + k] = b, ta[f * 3 + k] = s, tb[f * 3 + k] = t;
    }
  }
  std::vector<uint32_t> offsets, order;
  bucket_by_key(va, rep.size(), offsets, order);
  // Per slot of `order`: the edge's length at the first use of each unique edge (0 elsewhere),
  // negative for seams; summed serially in key order below so the result is deterministic.
  std::vector<double> edge_length(nh, 0.0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rep.size(), 2048), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t a = r.begin(); a != r.end(); ++a) {
      auto* b = order.data() + offsets[a];
      auto* e = order.data() + offsets[a + 1];
      std::sort(b, e, [&](uint32_t x, uint32_t y) { return vb[x] < vb[y] || (vb[x] == vb[y] && x < y); });
      for (auto* run = b; run < e;) {
        auto* end = run + 1;
        bool same_uv = true;
        for (; end < e && vb[*end] == vb[*run]; ++end) same_uv &= ta[*end] == ta[*run] && tb[*end] == tb[*run];
        const double len = length(to_double(m.positions[rep[a]]) - to_double(m.positions[rep[vb[*run]]]));
        edge_length[size_t(run - order.data())] = end - run >= 2 && !same_uv ? -len : len;
        run = end;
      }
    }
  });
  double total = 0, seams = 0;
  for (double len : edge_length) total += std::abs(len), seams += len < 0 ? -len : 0.0;
  return total > 0 ? seams / total : 0.0;
}

enum : uint8_t { kDegenerateUv = 1, kDegenerate3d = 2 };

// Per-triangle values the report is summed from. Stretch is at UV scale 1; a group scales it by
// its normalization s (singular values scale by 1/s).
struct TriangleMeasures {
  std::vector<double> area3d, area_uv;  // area_uv is signed: > 0 counter-clockwise
  std::vector<uint8_t> flags;
  std::vector<double> angle_sq_deg, angle_max_deg;  // over the 3 corners of valid triangles
  std::vector<double> sigma_sq_sum, sigma_max;      // Sander a + c and largest singular value
};

bool valid(const TriangleMeasures& t, size_t f) { return t.flags[f] == 0; }

double dot(Vec2d a, Vec2d b) { return a.x * b.x + a.y * b.y; }

// Interior angle at p of triangle (p, next, prev), as uvmetrics.corner_angles computes it.
template <typename V>
double corner_angle(V p, V next, V prev) {
  const V e1 = next - p, e2 = prev - p;
  const double n1 = std::sqrt(dot(e1, e1)), n2 = std::sqrt(dot(e2, e2));
  return std::acos(std::clamp(dot(e1, e2) / std::max(n1 * n2, 1e-300), -1.0, 1.0));
}

TriangleMeasures measure_triangles(const Mesh& m) {
  const size_t nf = m.triangles.size();
  TriangleMeasures t;
  t.area3d.resize(nf);
  t.area_uv.resize(nf);
  t.flags.assign(nf, 0);
  t.angle_sq_deg.assign(nf, 0);
  t.angle_max_deg.assign(nf, 0);
  t.sigma_sq_sum.assign(nf, 0);
  t.sigma_max.assign(nf, 0);
  auto corners = [&](size_t f, Vec3d* q, Vec2d* p) {
    for (int k = 0; k < 3; ++k) {
      q[k] = to_double(m.positions[m.triangles[f][k]]);
      const Vec2f u = m.uv.at(f, k);
      p[k] = {double(u.x), double(u.y)};
    }
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nf, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      Vec3d q[3];
      Vec2d p[3];
      corners(f, q, p);
      t.area3d[f] = 0.5 * length(cross(q[1] - q[0], q[2] - q[0]));
      const Vec2d d1 = p[1] - p[0], d2 = p[2] - p[0];
      const double a = 0.5 * (d1.x * d2.y - d1.y * d2.x);
      t.area_uv[f] = std::isfinite(a) ? a : 0.0;  // non-finite UVs: degenerate (flag below)
      if (!std::isfinite(a)) t.flags[f] = kDegenerateUv;
    }
  });
  double total3d = 0, total_uv = 0;
  for (size_t f = 0; f < nf; ++f) total3d += t.area3d[f], total_uv += std::abs(t.area_uv[f]);
  const double eps3d = kRelativeDegenerate * std::max(total3d, 1e-300);
  const double eps_uv = kRelativeDegenerate * std::max(total_uv, 1e-300);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nf, 2048), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      if (std::abs(t.area_uv[f]) <= eps_uv) t.flags[f] |= kDegenerateUv;
      if (!(t.area3d[f] > eps3d)) t.flags[f] |= kDegenerate3d;
      if (!valid(t, f)) continue;
      Vec3d q[3];
      Vec2d p[3];
      corners(f, q, p);
      for (int k = 0; k < 3; ++k) {
        const int n = (k + 1) % 3, b = (k + 2) % 3;
        const double d = (corner_angle(p[k], p[n], p[b]) - corner_angle(q[k], q[n], q[b])) * (180.0 / kPi);
        t.angle_sq_deg[f] += d * d;
        t.angle_max_deg[f] = std::max(t.angle_max_deg[f], std::abs(d));
      }
      // Sander et al. 2001: partial derivatives of the map UV -> 3D.
      const double two_a = 2 * t.area_uv[f];
      const Vec3d ss = (q[0] * (p[1].y - p[2].y) + q[1] * (p[2].y - p[0].y) + q[2] * (p[0].y - p[1].y)) * (1 / two_a);
      const Vec3d st = (q[0] * (p[2].x - p[1].x) + q[1] * (p[0].x - p[2].x) + q[2] * (p[1].x - p[0].x)) * (1 / two_a);
      const double a = dot(ss, ss), b = dot(ss, st), c = dot(st, st);
      t.sigma_sq_sum[f] = a + c;
      t.sigma_max[f] = std::sqrt(0.5 * ((a + c) + std::sqrt((a - c) * (a - c) + 4 * b * b)));
    }
  });
  return t;
}

// Stats per `out` group. Orientation (flipped, mirrored) is decided per `orient` group: a face is
// flipped when its sign is the minority of its orient group (a tie counts the CCW faces), and all
// faces of an orient group with more CW than CCW faces are mirrored. Stretch and area use the
// normalization of the face's out group.
std::vector<DistortionStats> group_stats(const TriangleMeasures& t, const Labels& out, const Labels& orient) {
  const size_t nf = t.flags.size();
  std::vector<uint32_t> pos(orient.count, 0), neg(orient.count, 0);
  std::vector<double> total3d(out.count, 0), total_uv(out.count, 0);
  for (size_t f = 0; f < nf; ++f) {
    total3d[out.of_face[f]] += t.area3d[f];
    total_uv[out.of_face[f]] += std::abs(t.area_uv[f]);
    if (t.flags[f] & kDegenerateUv) continue;
    (t.area_uv[f] > 0 ? pos : neg)[orient.of_face[f]]++;
  }
  // The per-face terms that need the group's scale s (log, sqrt) in parallel; sums stay serial.
  std::vector<double> l2_term(nf, 0), linf_term(nf, 0), area_term(nf, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nf, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      if (!valid(t, f)) continue;
      const uint32_t g = out.of_face[f];
      const double scale2 = total_uv[g] > 0 ? total3d[g] / total_uv[g] : 1.0;  // s^2
      const double w = t.area3d[f];
      l2_term[f] = w * (t.sigma_sq_sum[f] / scale2) / 2;
      linf_term[f] = t.sigma_max[f] / std::sqrt(scale2);
      area_term[f] = w * std::abs(std::log(std::abs(t.area_uv[f]) * scale2 / w));
    }
  });
  struct Sums {
    uint64_t corners = 0;
    double angle_sq = 0, weight = 0, l2 = 0, area = 0;
  };
  std::vector<Sums> sums(out.count);
  std::vector<DistortionStats> stats(out.count);
  for (DistortionStats& s : stats) s.linf_stretch = 0;
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t g = out.of_face[f], o = orient.of_face[f];
    DistortionStats& s = stats[g];
    ++s.faces;
    if (neg[o] > pos[o]) ++s.mirrored_faces;
    if (t.flags[f] & kDegenerateUv) {
      ++s.degenerate_uv;
      continue;
    }
    if (pos[o] > neg[o] ? t.area_uv[f] < 0 : t.area_uv[f] > 0) ++s.flipped;
    if (!valid(t, f)) continue;
    Sums& u = sums[g];
    u.corners += 3;
    u.angle_sq += t.angle_sq_deg[f];
    s.angle_max_deg = std::max(s.angle_max_deg, t.angle_max_deg[f]);
    u.weight += t.area3d[f];
    u.l2 += l2_term[f];
    s.linf_stretch = std::max(s.linf_stretch, linf_term[f]);
    u.area += area_term[f];
  }
  for (uint32_t g = 0; g < out.count; ++g) {
    DistortionStats& s = stats[g];
    const Sums& u = sums[g];
    if (u.corners == 0) {  // no valid triangle: the neutral values of DistortionStats
      s.l2_stretch = s.linf_stretch = 1;
      continue;
    }
    s.angle_rms_deg = std::sqrt(u.angle_sq / double(u.corners));
    s.l2_stretch = std::sqrt(u.l2 / u.weight);
    s.area_distortion = u.area / u.weight;
  }
  return stats;
}

// Number of equal entries between the two index triples (uvmetrics counts the 3x3 matches).
int shared_uv_indices(const Tri& a, const Tri& b) {
  int n = 0;
  for (uint32_t x : a)
    for (uint32_t y : b) n += x == y;
  return n;
}

struct Coverage {
  uint64_t covered = 0, overlapped = 0;
};

// Texel states: empty, covered once (first[] holds the triangle), covered by several pairwise
// benign triangles (their ids in a per-band side table: only float rounding on shared edges gets
// there), overlapped (final).
enum : uint8_t { kEmpty = 0, kSingle = 1, kBenignMulti = 2, kOverlapped = 3 };

// Overlap and coverage at res x res, uvmetrics' rasterization: texel centre (i, j) at
// ((i+0.5)/res, (j+0.5)/res); every non-degenerate triangle rasterized as CCW with a top-left style
// fill rule. Rows are split into bands, one TBB task per band, each scanning the triangles whose
// row range meets it; the texel state does not depend on the order of hits.
Coverage rasterize(const Mesh& m, const TriangleMeasures& t, const Labels& charts, uint32_t res) {
  const size_t nf = m.triangles.size();
  const double r = double(res);
  // Integer texel bounds per triangle; y0 > y1 marks a triangle that covers no texel centre.
  std::vector<int32_t> x0(nf, 0), x1(nf, -1), y0(nf, 0), y1(nf, -1);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nf, 4096), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t f = range.begin(); f != range.end(); ++f) {
      if (t.flags[f] & kDegenerateUv) continue;
      double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
      for (int k = 0; k < 3; ++k) {
        const Vec2f u = m.uv.at(f, k);
        const double p[2] = {double(u.x) * r - 0.5, double(u.y) * r - 0.5};
        for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
      }
      int32_t b[4];
      bool empty = false;
      for (int a = 0; a < 2; ++a) {
        const double l = std::max(std::ceil(lo[a]), 0.0), h = std::min(std::floor(hi[a]), r - 1);
        empty |= !(l <= h);
        b[2 * a] = int32_t(std::min(l, r)), b[2 * a + 1] = int32_t(std::max(h, -1.0));
      }
      if (empty) continue;
      x0[f] = b[0], x1[f] = b[1], y0[f] = b[2], y1[f] = b[3];
    }
  });

  const size_t texels = size_t(res) * res;
  std::vector<uint32_t> first(texels);
  std::vector<uint8_t> state(texels, kEmpty);
  const uint32_t band_rows = 32;
  const uint32_t bands = (res + band_rows - 1) / band_rows;
  // Triangles at most band_rows rows tall, by first band (a band also scans the band before it);
  // taller ones in one list every band scans. O(triangles) memory, each short triangle seen twice.
  std::vector<uint32_t> start_band(nf, bands), short_offsets, short_order, tall;
  for (uint32_t f = 0; f < nf; ++f) {
    if (x0[f] > x1[f] || y0[f] > y1[f]) continue;
    if (y1[f] - y0[f] < int32_t(band_rows)) start_band[f] = uint32_t(y0[f]) / band_rows;
    else tall.push_back(f);
  }
  bucket_by_key(start_band, bands + 1, short_offsets, short_order);  // bucket `bands`: skipped ones
  std::vector<Coverage> band_coverage(bands);
  auto benign = [&](uint32_t a, uint32_t b) {
    return charts.of_face[a] == charts.of_face[b] && shared_uv_indices(m.uv.index[a], m.uv.index[b]) >= 2 &&
           (t.area_uv[a] > 0) == (t.area_uv[b] > 0);
  };
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, bands, 1), [&](const tbb::blocked_range<uint32_t>& br) {
    for (uint32_t band = br.begin(); band != br.end(); ++band) {
      const int32_t row0 = int32_t(band * band_rows), row1 = int32_t(std::min(res, (band + 1) * band_rows)) - 1;
      std::unordered_map<size_t, std::vector<uint32_t>> multi;  // kBenignMulti texels -> triangles
      auto hit = [&](size_t texel, uint32_t f) {
        uint8_t& s = state[texel];
        if (s == kEmpty) {
          s = kSingle;
          first[texel] = f;
        } else if (s == kSingle) {
          if (!benign(first[texel], f)) {
            s = kOverlapped;
          } else {
            s = kBenignMulti;
            multi[texel] = {first[texel], f};
          }
        } else if (s == kBenignMulti) {
          std::vector<uint32_t>& ids = multi[texel];
          const bool ok = std::all_of(ids.begin(), ids.end(), [&](uint32_t g) { return benign(g, f); });
          if (ok) {
            ids.push_back(f);
          } else {
            s = kOverlapped;
            multi.erase(texel);
          }
        }
      };
      auto draw = [&](uint32_t f) {
        if (y0[f] > row1 || y1[f] < row0) return;
        double px[3], py[3];
        for (int k = 0; k < 3; ++k) {
          const Vec2f u = m.uv.at(f, k);
          px[k] = double(u.x) * r - 0.5;
          py[k] = double(u.y) * r - 0.5;
        }
        const double cw = (px[1] - px[0]) * (py[2] - py[0]) - (py[1] - py[0]) * (px[2] - px[0]);
        if (cw < 0) std::swap(px[1], px[2]), std::swap(py[1], py[2]);
        double dx[3], dy[3];
        bool own[3];
        for (int k = 0; k < 3; ++k) {
          dx[k] = px[(k + 1) % 3] - px[k];
          dy[k] = py[(k + 1) % 3] - py[k];
          own[k] = dy[k] < 0 || (dy[k] == 0 && dx[k] > 0);
        }
        for (int32_t y = std::max(y0[f], row0); y <= std::min(y1[f], row1); ++y) {
          double wy[3];
          for (int k = 0; k < 3; ++k) wy[k] = dx[k] * (double(y) - py[k]);
          const size_t row = size_t(y) * res;
          for (int32_t x = x0[f]; x <= x1[f]; ++x) {
            bool inside = true;
            for (int k = 0; k < 3 && inside; ++k) {
              const double w = wy[k] - dy[k] * (double(x) - px[k]);
              inside = w > 0 || (w == 0 && own[k]);
            }
            if (inside) hit(row + size_t(x), f);
          }
        }
      };
      for (uint32_t i = short_offsets[band > 0 ? band - 1 : 0]; i < short_offsets[band + 1]; ++i) draw(short_order[i]);
      for (uint32_t f : tall) draw(f);
      Coverage& c = band_coverage[band];
      for (size_t i = size_t(row0) * res; i < size_t(row1 + 1) * res; ++i) {
        c.covered += state[i] != kEmpty;
        c.overlapped += state[i] == kOverlapped;
      }
    }
  });
  Coverage total;
  for (const Coverage& c : band_coverage) total.covered += c.covered, total.overlapped += c.overlapped;
  return total;
}

bool uvs_in_unit_square(const Mesh& m) {
  std::vector<uint8_t> used(m.uv.values.size(), 0);
  for (const Tri& t : m.uv.index)
    for (uint32_t i : t) used[i] = 1;
  for (size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    const Vec2f u = m.uv.values[i];
    for (double c : {double(u.x), double(u.y)})
      if (!(c >= -1e-6 && c <= 1 + 1e-6)) return false;  // also false for NaN
  }
  return true;
}

// The segment most of a chart's faces belong to (ties: the smaller index); -1 without segments.
std::vector<int32_t> chart_segments(const Mesh& m, const Labels& charts) {
  std::vector<int32_t> seg(charts.count, -1);
  if (m.face_segment.empty()) return seg;
  // (chart, segment) pairs sorted: each chart's votes are one run per segment.
  std::vector<uint64_t> key(m.face_segment.size());
  for (size_t f = 0; f < key.size(); ++f)
    key[f] = uint64_t(charts.of_face[f]) << 32 | uint32_t(int64_t(m.face_segment[f]) + 1);
  std::sort(key.begin(), key.end());
  std::vector<size_t> best(charts.count, 0);
  for (size_t i = 0; i < key.size();) {
    size_t j = i;
    while (j < key.size() && key[j] == key[i]) ++j;
    const uint32_t c = uint32_t(key[i] >> 32);
    if (j - i > best[c]) best[c] = j - i, seg[c] = int32_t(int64_t(key[i] & 0xffffffffu) - 1);
    i = j;
  }
  return seg;
}

// Everything but the seam ratio and the unit-square test.
void measure_layout(const Mesh& mesh, DistortionReport& report) {
  const uint32_t raster_resolution = report.raster_resolution;

  const Labels uv_charts = uv_edge_components(mesh.uv.index, mesh.uv.values.size());
  report.chart_count = uv_charts.count;
  const TriangleMeasures t = measure_triangles(mesh);

  Labels whole;
  whole.count = 1;
  whole.of_face.assign(mesh.triangles.size(), 0);
  report.mesh = group_stats(t, whole, uv_charts)[0];

  std::vector<int32_t> chart_ids;
  const bool own_charts = !mesh.face_chart.empty();
  const Labels charts = own_charts ? face_chart_groups(mesh.face_chart, chart_ids) : uv_charts;
  const std::vector<DistortionStats> per_chart = group_stats(t, charts, charts);
  const std::vector<int32_t> segments = chart_segments(mesh, charts);
  report.charts.resize(charts.count);
  for (uint32_t c = 0; c < charts.count; ++c) {
    ChartReport& cr = report.charts[c];
    cr.id = own_charts ? uint32_t(chart_ids[c]) : c;
    cr.segment = segments[c];
    cr.stats = per_chart[c];
  }

  const Coverage cov = rasterize(mesh, t, uv_charts, raster_resolution);
  report.overlap_texels = cov.overlapped;
  report.overlap_fraction = cov.covered ? double(cov.overlapped) / double(cov.covered) : 0.0;
  report.utilization = double(cov.covered) / (double(raster_resolution) * double(raster_resolution));
}

}  // namespace
}  // namespace texforge::unwrap_impl

namespace texforge {

DistortionReport measure_distortion(const Mesh& mesh, uint32_t raster_resolution) {
  using namespace unwrap_impl;
  if (mesh.uv.empty()) throw Error("mesh has no UVs");
  if (raster_resolution == 0) throw Error("raster resolution must be at least 1");
  if (mesh.uv.index.size() != mesh.triangles.size()) throw Error("uv index count differs from the triangle count");
  DistortionReport report;
  report.raster_resolution = raster_resolution;
  // The seam ratio needs nothing else: it runs beside the rest.
  tbb::parallel_invoke([&] { report.seam_ratio = seam_ratio(mesh); }, [&] { measure_layout(mesh, report); });
  report.uv_in_unit_square = uvs_in_unit_square(mesh);
  return report;
}

}  // namespace texforge
