// Adaptive longest-edge subdivision with Phong-tessellated midpoints (see prepare.hpp).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <unordered_map>

#include "prepare/prepare.hpp"

namespace texforge {
namespace {

uint64_t edge_key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a); }

// Area-weighted vertex normals from the positions.
std::vector<Vec3f> vertex_normals(const Mesh& m) {
  std::vector<Vec3f> n(m.positions.size(), Vec3f{0, 0, 0});
  for (const Tri& t : m.triangles) {
    const Vec3f fn = cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    for (uint32_t v : t) n[v] = n[v] + fn;
  }
  for (Vec3f& v : n) v = normalized(v);
  return n;
}

// Phong tessellation of the edge midpoint: the midpoint projected onto both end vertices' tangent
// planes, averaged, blended with the flat midpoint by alpha.
Vec3f phong_midpoint(Vec3f a, Vec3f b, Vec3f na, Vec3f nb, float alpha) {
  const Vec3f m = (a + b) * 0.5f;
  const Vec3f pa = m - na * dot(m - a, na), pb = m - nb * dot(m - b, nb);
  return m * (1.f - alpha) + (pa + pb) * (0.5f * alpha);
}

// A new triangle as three corner codes: 0..2 the face's corners, 3 + k the midpoint of edge k
// (corner k to corner k + 1).
using Pattern = std::array<uint8_t, 3>;

// The face's triangles for its marked edges (bit k: edge k). `len2(code_a, code_b)` is a squared
// distance between two corner codes (for the quad's shorter diagonal).
template <typename Len2>
int triangulate(unsigned marked, Len2 len2, Pattern out[4]) {
  const int count = std::popcount(marked);
  if (count == 0) {
    out[0] = {0, 1, 2};
    return 1;
  }
  if (count == 3) {
    out[0] = {0, 3, 5}, out[1] = {3, 1, 4}, out[2] = {5, 4, 2}, out[3] = {3, 4, 5};
    return 4;
  }
  if (count == 1) {
    const int k = marked & 1 ? 0 : marked & 2 ? 1 : 2;
    const uint8_t c0 = uint8_t(k), c1 = uint8_t((k + 1) % 3), c2 = uint8_t((k + 2) % 3), m = uint8_t(3 + k);
    out[0] = {c0, m, c2}, out[1] = {m, c1, c2};
    return 2;
  }
  // Two: edges r and r + 1 are marked, edge r + 2 is not.
  const int r = !(marked & 4) ? 0 : !(marked & 1) ? 1 : 2;
  const uint8_t c0 = uint8_t(r), c1 = uint8_t((r + 1) % 3), c2 = uint8_t((r + 2) % 3);
  const uint8_t m0 = uint8_t(3 + r), m1 = uint8_t(3 + (r + 1) % 3);
  out[0] = {m0, c1, m1};
  if (len2(c0, m1) <= len2(m0, c2)) out[1] = {c0, m0, m1}, out[2] = {c0, m1, c2};
  else out[1] = {c0, m0, c2}, out[2] = {m0, m1, c2};
  return 3;
}

// Splits a corner attribute along the marked edges: midpoint values are shared by the faces on
// both sides when they use the same two values (not a seam of this attribute).
template <typename T, typename Mix>
void split_corners(CornerAttribute<T>& attr, const std::vector<Tri>& old_tris, const std::vector<std::array<Pattern, 4>>& pats,
                   const std::vector<uint8_t>& npat, Mix mix) {
  if (attr.empty()) return;
  std::vector<Tri> index;
  index.reserve(attr.index.size() * 2);
  std::unordered_map<uint64_t, uint32_t> mid;
  for (size_t f = 0; f < old_tris.size(); ++f) {
    const Tri& t = attr.index[f];
    uint32_t code[6] = {t[0], t[1], t[2], 0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      const auto [it, fresh] = mid.try_emplace(edge_key(a, b), uint32_t(attr.values.size()));
      if (fresh) attr.values.push_back(mix(attr.values[a], attr.values[b]));
      code[3 + k] = it->second;
    }
    for (int i = 0; i < npat[f]; ++i) {
      const Pattern& p = pats[f][size_t(i)];
      index.push_back({code[p[0]], code[p[1]], code[p[2]]});
    }
  }
  attr.index = std::move(index);
  // Values made for unmarked edges are unused: harmless but wasteful; drop them.
  std::vector<uint32_t> remap(attr.values.size(), UINT32_MAX);
  std::vector<T> kept;
  for (Tri& t : attr.index)
    for (uint32_t& i : t) {
      if (remap[i] == UINT32_MAX) remap[i] = uint32_t(kept.size()), kept.push_back(attr.values[i]);
      i = remap[i];
    }
  attr.values = std::move(kept);
}

}  // namespace

Mesh subdivide_adaptive(const Mesh& input, const std::function<bool(const Vec3f&, const Vec3f&, const Vec3f&)>& split,
                        const SubdivideOptions& o, SubdivideReport* report) {
  Mesh m = input;
  m.tangent = {};
  SubdivideReport rep;
  rep.faces_before = uint32_t(m.triangles.size()), rep.vertices_before = uint32_t(m.positions.size());
  std::vector<Vec3f> normal = vertex_normals(m);
  const float alpha = std::clamp(o.smooth, 0.f, 1.f);
  const bool colors = m.colors.size() == m.positions.size();
  for (int level = 0; level < o.max_levels; ++level) {
    const size_t F = m.triangles.size();
    std::unordered_map<uint64_t, uint32_t> marked;
    for (size_t f = 0; f < F; ++f) {
      const Tri& t = m.triangles[f];
      const Vec3f& a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
      if (!split(a, b, c)) continue;
      int k = 0;
      float best = -1.f;
      for (int e = 0; e < 3; ++e) {
        const Vec3f d = m.positions[t[(e + 1) % 3]] - m.positions[t[e]];
        if (dot(d, d) > best) best = dot(d, d), k = e;
      }
      if (!(best > 0.f)) continue;  // a degenerate point-face: nothing to split
      marked.emplace(edge_key(t[k], t[(k + 1) % 3]), 0);
    }
    if (marked.empty()) break;
    // Marks per face, and the resulting face count.
    std::vector<uint8_t> mask(F, 0);
    size_t faces_after = 0;
    for (size_t f = 0; f < F; ++f) {
      const Tri& t = m.triangles[f];
      for (int e = 0; e < 3; ++e)
        if (marked.count(edge_key(t[e], t[(e + 1) % 3]))) mask[f] |= uint8_t(1u << e);
      faces_after += 1 + size_t(std::popcount(unsigned(mask[f])));
    }
    if (faces_after > o.max_faces) break;
    // New vertices at the marked edges.
    for (size_t f = 0; f < F; ++f) {
      const Tri& t = m.triangles[f];
      for (int e = 0; e < 3; ++e) {
        if (!(mask[f] >> e & 1)) continue;
        uint32_t& id = marked[edge_key(t[e], t[(e + 1) % 3])];
        if (id != 0) continue;
        const uint32_t a = t[e], b = t[(e + 1) % 3];
        id = uint32_t(m.positions.size());
        m.positions.push_back(phong_midpoint(m.positions[a], m.positions[b], normal[a], normal[b], alpha));
        normal.push_back(normalized(normal[a] + normal[b]));
        if (colors) {
          const Vec4f ca = m.colors[a], cb = m.colors[b];
          m.colors.push_back({(ca.x + cb.x) * 0.5f, (ca.y + cb.y) * 0.5f, (ca.z + cb.z) * 0.5f, (ca.w + cb.w) * 0.5f});
        }
      }
    }
    // Re-triangulation.
    std::vector<std::array<Pattern, 4>> pats(F);
    std::vector<uint8_t> npat(F);
    std::vector<Tri> tris;
    tris.reserve(faces_after);
    std::vector<int32_t> seg, chart;
    const bool has_seg = m.face_segment.size() == F, has_chart = m.face_chart.size() == F;
    for (size_t f = 0; f < F; ++f) {
      const Tri& t = m.triangles[f];
      uint32_t code[6] = {t[0], t[1], t[2], 0, 0, 0};
      for (int e = 0; e < 3; ++e)
        if (mask[f] >> e & 1) code[3 + e] = marked[edge_key(t[e], t[(e + 1) % 3])];
      auto len2 = [&](uint8_t i, uint8_t j) {
        const Vec3f d = m.positions[code[i]] - m.positions[code[j]];
        return dot(d, d);
      };
      npat[f] = uint8_t(triangulate(mask[f], len2, pats[f].data()));
      for (int i = 0; i < npat[f]; ++i) {
        const Pattern& p = pats[f][size_t(i)];
        tris.push_back({code[p[0]], code[p[1]], code[p[2]]});
        if (has_seg) seg.push_back(m.face_segment[f]);
        if (has_chart) chart.push_back(m.face_chart[f]);
      }
    }
    split_corners(m.uv, m.triangles, pats, npat, [](Vec2f a, Vec2f b) { return (a + b) * 0.5f; });
    split_corners(m.normal, m.triangles, pats, npat, [](Vec3f a, Vec3f b) { return normalized(a + b); });
    m.triangles = std::move(tris);
    if (has_seg) m.face_segment = std::move(seg);
    if (has_chart) m.face_chart = std::move(chart);
    ++rep.passes;
  }
  for (const Tri& t : m.triangles) rep.still_large += split(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]) ? 1 : 0;
  rep.faces_after = uint32_t(m.triangles.size()), rep.vertices_after = uint32_t(m.positions.size());
  if (report) *report = rep;
  return m;
}

}  // namespace texforge
