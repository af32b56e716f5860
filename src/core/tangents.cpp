#include "core/tangents.hpp"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace texforge {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// ---------------------------------------------------------------------------------------------
// Exact welding: ids that are equal exactly when the keys are (open addressing, linear probing).

template <size_t K>
using Key = std::array<uint32_t, K>;

template <size_t K>
uint64_t hash_key(const Key<K>& k) {
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (uint32_t w : k) {
    h ^= w;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  }
  return h;
}

// ids[i] (i < n) numbered 0, 1, ... in order of first occurrence, equal exactly when the keys of
// the items are. `key_at(i, key)` fills item i's key and returns false for an item that equals
// nothing (a NaN value). Returns the number of distinct ids.
template <size_t K, typename KeyAt>
uint32_t weld(size_t n, const KeyAt& key_at, std::vector<uint32_t>& ids) {
  ids.assign(n, kNone);
  size_t capacity = 16;
  while (capacity < 2 * n) capacity <<= 1;
  std::vector<uint32_t> slot(capacity, kNone);  // the first item seen with that key
  uint32_t count = 0;
  Key<K> key, other;
  for (size_t i = 0; i < n; ++i) {
    if (!key_at(i, key)) {
      ids[i] = count++;
      continue;
    }
    for (size_t s = hash_key<K>(key) & (capacity - 1);; s = (s + 1) & (capacity - 1)) {
      if (slot[s] == kNone) {
        slot[s] = static_cast<uint32_t>(i);
        ids[i] = count++;
        break;
      }
      key_at(slot[s], other);
      if (other == key) {
        ids[i] = ids[slot[s]];
        break;
      }
    }
  }
  return count;
}

// The bits of x with -0 folded onto +0, so equal floats give equal words.
uint32_t float_word(float x) {
  if (x == 0.f) x = 0.f;
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

template <typename V, int N>
std::vector<uint32_t> value_ids(const std::vector<V>& values) {
  std::vector<uint32_t> ids;
  weld<N>(values.size(), [&](size_t i, Key<N>& k) {
    for (int c = 0; c < N; ++c) {
      if (std::isnan(values[i][c])) return false;
      k[c] = float_word(values[i][c]);
    }
    return true;
  }, ids);
  return ids;
}

// ---------------------------------------------------------------------------------------------
// Float helpers written as the reference evaluates them (single precision, same order), so the
// decisions that depend on exact zeros come out the same.

bool not_zero(float x) { return std::fabs(x) > FLT_MIN; }
bool not_zero(Vec3f v) { return not_zero(v.x) || not_zero(v.y) || not_zero(v.z); }
Vec3f unit_if_nonzero(Vec3f v) { return not_zero(v) ? v * (1.f / length(v)) : v; }
Vec3f project(Vec3f v, Vec3f n) { return v - n * dot(n, v); }
bool finite(Vec3f v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The normal as the glTF writer exports it: kept when its squared length is within 1e-4 of 1,
// else divided by its length ((0,0,1) when it has none).
Vec3f export_normal(Vec3f v) {
  const float l2 = v.x * v.x + v.y * v.y + v.z * v.z;
  if (std::fabs(l2 - 1.f) <= 1e-4f) return v;
  if (!(l2 > 0.f) || !std::isfinite(l2)) return {0.f, 0.f, 1.f};
  const float l = std::sqrt(l2);
  return {v.x / l, v.y / l, v.z / l};
}

// A unit vector perpendicular to n: the world axis least aligned with n, projected.
Vec3f any_perpendicular(Vec3f n) {
  if (!finite(n) || !not_zero(n)) return {1.f, 0.f, 0.f};
  const float ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
  const Vec3f axis = ax <= ay && ax <= az ? Vec3f{1, 0, 0} : (ay <= az ? Vec3f{0, 1, 0} : Vec3f{0, 0, 1});
  const Vec3f t = normalized(project(axis, normalized(n)));
  return finite(t) && not_zero(t) ? t : Vec3f{1.f, 0.f, 0.f};
}

enum : uint8_t { kOrientPreserving = 1, kGroupWithAny = 2, kDegenerate = 4 };

// Per-face first-order derivatives, normalized, pointing along +u and +v.
struct FaceFrame {
  Vec3f os, ot;
};

// Angle at corner c of face f measured in the plane of n (the reference's weight).
float corner_angle(const Vec3f p[3], int c, Vec3f n) {
  const Vec3f v1 = unit_if_nonzero(project(p[(c + 2) % 3] - p[c], n));
  const Vec3f v2 = unit_if_nonzero(project(p[(c + 1) % 3] - p[c], n));
  const float cs = std::clamp(dot(v1, v2), -1.f, 1.f);
  return static_cast<float>(std::acos(cs));
}

}  // namespace

void compute_normals(Mesh& mesh) {
  const size_t nv = mesh.positions.size(), nf = mesh.triangles.size();
  std::vector<Vec3d> sum(nv, Vec3d{0, 0, 0});
  std::vector<uint32_t> first_face(nv, kNone);  // first valid face around each position
  std::vector<Vec3d> face_normal(nf);
  std::vector<uint8_t> valid(nf, 0);
  uint32_t first_valid = kNone;
  for (size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.triangles[f];
    const Vec3d p[3] = {to_double(mesh.positions[t[0]]), to_double(mesh.positions[t[1]]),
                        to_double(mesh.positions[t[2]])};
    const Vec3d c = cross(p[1] - p[0], p[2] - p[0]);
    const double len = length(c);
    if (!(len > 0) || !std::isfinite(len)) continue;
    const Vec3d n = c * (1.0 / len);
    face_normal[f] = n;
    valid[f] = 1;
    if (first_valid == kNone) first_valid = static_cast<uint32_t>(f);
    for (int k = 0; k < 3; ++k) {
      const Vec3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
      // atan2(|a x b|, a.b) is accurate at any angle, unlike acos of a normalized dot.
      const double angle = std::atan2(length(cross(a, b)), dot(a, b));
      sum[t[k]] = sum[t[k]] + n * angle;
      if (first_face[t[k]] == kNone) first_face[t[k]] = static_cast<uint32_t>(f);
    }
  }
  const Vec3d fallback = first_valid == kNone ? Vec3d{0, 0, 1} : face_normal[first_valid];
  std::vector<Vec3f> values(nv);
  for (size_t v = 0; v < nv; ++v) {
    const double len = length(sum[v]);
    Vec3d n;
    if (len > 1e-12 && std::isfinite(len)) {
      n = sum[v] * (1.0 / len);
    } else {
      n = first_face[v] == kNone ? fallback : face_normal[first_face[v]];
    }
    values[v] = {static_cast<float>(n.x), static_cast<float>(n.y), static_cast<float>(n.z)};
  }
  mesh.normal.values = std::move(values);
  mesh.normal.index = mesh.triangles;
}

void compute_tangents(Mesh& mesh) {
  const size_t nf = mesh.triangles.size();
  if (mesh.uv.empty()) throw Error("compute_tangents: the mesh has no uv coordinates");
  if (mesh.normal.empty()) throw Error("compute_tangents: the mesh has no normals");
  if (mesh.uv.index.size() != nf || mesh.normal.index.size() != nf) {
    throw Error("compute_tangents: uv or normal index count differs from the triangle count");
  }
  const size_t nc = 3 * nf;
  if (nc >= kNone) throw Error("compute_tangents: too many triangles");

  // Normals as exported, then corners welded into vertices by (position, normal, uv) value.
  std::vector<Vec3f> normals(mesh.normal.values.size());
  for (size_t i = 0; i < normals.size(); ++i) normals[i] = export_normal(mesh.normal.values[i]);
  const std::vector<uint32_t> pos_id = value_ids<Vec3f, 3>(mesh.positions);
  const std::vector<uint32_t> nrm_id = value_ids<Vec3f, 3>(normals);
  const std::vector<uint32_t> uv_id = value_ids<Vec2f, 2>(mesh.uv.values);
  auto corner_position = [&](size_t c) { return mesh.positions[mesh.triangles[c / 3][c % 3]]; };
  auto corner_normal = [&](size_t c) { return normals[mesh.normal.index[c / 3][c % 3]]; };
  auto corner_uv = [&](size_t c) { return mesh.uv.values[mesh.uv.index[c / 3][c % 3]]; };
  std::vector<uint32_t> vertex;  // welded vertex of each corner
  const uint32_t nvert = weld<3>(nc, [&](size_t c, Key<3>& k) {
    const size_t f = c / 3, i = c % 3;
    k = {pos_id[mesh.triangles[f][i]], nrm_id[mesh.normal.index[f][i]], uv_id[mesh.uv.index[f][i]]};
    return true;
  }, vertex);

  // Face frames and flags. A face with two equal positions is degenerate and sits out the
  // grouping; a face with zero uv area (or zero derivatives) groups with anything.
  std::vector<FaceFrame> frame(nf, FaceFrame{{0, 0, 0}, {0, 0, 0}});
  std::vector<uint8_t> flags(nf, 0);
  for (size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.triangles[f];
    const uint32_t a = pos_id[t[0]], b = pos_id[t[1]], c = pos_id[t[2]];
    if (a == b || a == c || b == c) {
      flags[f] = kDegenerate;
      continue;
    }
    const Vec3f p1 = mesh.positions[t[0]], p2 = mesh.positions[t[1]], p3 = mesh.positions[t[2]];
    const Vec2f t1 = corner_uv(3 * f), t2 = corner_uv(3 * f + 1), t3 = corner_uv(3 * f + 2);
    const float t21x = t2.x - t1.x, t21y = t2.y - t1.y, t31x = t3.x - t1.x, t31y = t3.y - t1.y;
    const Vec3f d1 = p2 - p1, d2 = p3 - p1;
    const float area2 = t21x * t31y - t21y * t31x;  // twice the signed uv area
    const Vec3f os = d1 * t31y - d2 * t21y;         // area2 * dP/du
    const Vec3f ot = d2 * t21x - d1 * t31x;         // area2 * dP/dv
    uint8_t fl = kGroupWithAny | (area2 > 0 ? kOrientPreserving : 0);
    if (not_zero(area2)) {
      const float abs_area = std::fabs(area2), len_s = length(os), len_t = length(ot);
      const float s = area2 > 0 ? 1.f : -1.f;
      if (not_zero(len_s)) frame[f].os = os * (s / len_s);
      if (not_zero(len_t)) frame[f].ot = ot * (s / len_t);
      if (not_zero(len_s / abs_area) && not_zero(len_t / abs_area)) fl &= ~kGroupWithAny;
    }
    flags[f] = fl;
  }

  // Edge neighbours between good faces: an edge a->b of one face pairs with b->a of another.
  // Edges are bucketed by their smaller vertex (faces ascending, as filled), each bucket sorted
  // by the other vertex; within a run the reference pairs greedily in face order.
  std::vector<std::array<uint32_t, 3>> neighbor(nf, {kNone, kNone, kNone});
  {
    std::vector<uint32_t> start(size_t(nvert) + 1, 0);
    for (size_t f = 0; f < nf; ++f) {
      if (flags[f] & kDegenerate) continue;
      for (int i = 0; i < 3; ++i) ++start[std::min(vertex[3 * f + i], vertex[3 * f + (i + 1) % 3]) + 1];
    }
    for (size_t v = 0; v < nvert; ++v) start[v + 1] += start[v];
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    std::vector<uint32_t> edges(start[nvert]);  // corner id 3f+i = edge i of face f
    for (size_t f = 0; f < nf; ++f) {
      if (flags[f] & kDegenerate) continue;
      for (int i = 0; i < 3; ++i) {
        edges[fill[std::min(vertex[3 * f + i], vertex[3 * f + (i + 1) % 3])]++] = static_cast<uint32_t>(3 * f + i);
      }
    }
    auto from = [&](uint32_t e) { return vertex[e]; };
    auto to = [&](uint32_t e) { return vertex[e - e % 3 + (e % 3 + 1) % 3]; };
    auto other = [&](uint32_t e) { return std::max(from(e), to(e)); };
    for (size_t v = 0; v < nvert; ++v) {
      const auto first = edges.begin() + start[v], last = edges.begin() + start[v + 1];
      std::stable_sort(first, last, [&](uint32_t x, uint32_t y) { return other(x) < other(y); });
      for (auto run = first; run != last;) {
        auto run_end = run;
        while (run_end != last && other(*run_end) == other(*run)) ++run_end;
        for (auto x = run; x != run_end; ++x) {
          const uint32_t fa = *x / 3, ea = *x % 3;
          if (neighbor[fa][ea] != kNone) continue;
          for (auto y = x + 1; y != run_end; ++y) {
            const uint32_t fb = *y / 3, eb = *y % 3;
            if (from(*x) == to(*y) && to(*x) == from(*y) && neighbor[fb][eb] == kNone) {
              neighbor[fa][ea] = fb;
              neighbor[fb][eb] = fa;
              break;
            }
          }
        }
        run = run_end;
      }
    }
  }

  // Groups: around each vertex, faces reached through edges incident to it, with the group's
  // orientation. A depth-first walk in the reference's order (left neighbour, then right),
  // which decides the orientation a group-with-anything face takes.
  std::vector<uint32_t> corner_group(nc, kNone);
  std::vector<uint32_t> group_vertex, group_begin, group_faces;
  std::vector<uint8_t> group_orient;
  {
    std::vector<uint32_t> stack;
    for (size_t f = 0; f < nf; ++f) {
      if (flags[f] & (kDegenerate | kGroupWithAny)) continue;
      for (int i = 0; i < 3; ++i) {
        if (corner_group[3 * f + i] != kNone) continue;
        const auto g = static_cast<uint32_t>(group_vertex.size());
        const uint32_t v = vertex[3 * f + i];
        const uint8_t orient = flags[f] & kOrientPreserving;
        group_vertex.push_back(v);
        group_orient.push_back(orient);
        group_begin.push_back(static_cast<uint32_t>(group_faces.size()));
        corner_group[3 * f + i] = g;
        group_faces.push_back(static_cast<uint32_t>(f));
        stack.assign({neighbor[f][(i + 2) % 3], neighbor[f][i]});
        while (!stack.empty()) {
          const uint32_t t = stack.back();
          stack.pop_back();
          if (t == kNone) continue;
          int j = 0;
          while (j < 3 && vertex[3 * t + j] != v) ++j;
          if (j == 3 || corner_group[3 * t + j] != kNone) continue;
          if ((flags[t] & kGroupWithAny) && corner_group[3 * t] == kNone && corner_group[3 * t + 1] == kNone &&
              corner_group[3 * t + 2] == kNone) {
            flags[t] = static_cast<uint8_t>((flags[t] & ~kOrientPreserving) | orient);
          }
          if ((flags[t] & kOrientPreserving) != orient) continue;
          corner_group[3 * t + j] = g;
          group_faces.push_back(t);
          stack.push_back(neighbor[t][(j + 2) % 3]);
          stack.push_back(neighbor[t][j]);
        }
      }
    }
    group_begin.push_back(static_cast<uint32_t>(group_faces.size()));
  }

  // One tangent per group (per sub-group where the reference splits one). Each member face adds
  // its dP/du projected onto the vertex normal's plane, weighted by its corner angle there.
  std::vector<Vec4f> values;
  std::vector<uint32_t> corner_tangent(nc, kNone);
  {
    constexpr size_t kExactSubgroups = 256;
    struct Member {
      uint32_t face;
      uint8_t corner;
      bool any;
      Vec3f os, ot;  // projected, normalized when non-zero
      float angle;
    };
    std::vector<Member> members;
    std::vector<uint8_t> rows;         // membership row of each distinct sub-group
    std::vector<uint32_t> row_values;  // its tangent value
    std::vector<uint8_t> row;
    // The reference's default angular threshold, 180 degrees: only exactly opposite frames split.
    const float threshold = static_cast<float>(std::cos((180.0f * std::numbers::pi_v<float>) / 180.0f));
    for (size_t g = 0; g + 1 < group_begin.size(); ++g) {
      const uint32_t v = group_vertex[g];
      const float w = group_orient[g] ? 1.f : -1.f;
      const auto fb = group_faces.begin() + group_begin[g], fe = group_faces.begin() + group_begin[g + 1];
      std::sort(fb, fe);
      members.clear();
      for (auto it = fb; it != fe; ++it) {
        const uint32_t f = *it;
        int c = 0;
        while (vertex[3 * f + c] != v) ++c;
        const Vec3f n = corner_normal(3 * f + c);
        const Vec3f p[3] = {corner_position(3 * f), corner_position(3 * f + 1), corner_position(3 * f + 2)};
        const bool any = (flags[f] & kGroupWithAny) != 0;
        members.push_back({f, static_cast<uint8_t>(c), any, unit_if_nonzero(project(frame[f].os, n)),
                           unit_if_nonzero(project(frame[f].ot, n)), any ? 0.f : corner_angle(p, c, n)});
      }
      const size_t k = members.size();
      const Vec3f n = corner_normal(3 * members[0].face + members[0].corner);
      auto evaluate = [&](const uint8_t* in) {
        Vec3f sum{0, 0, 0};
        for (size_t b = 0; b < k; ++b) {
          if (in[b] && !members[b].any) sum = sum + members[b].os * members[b].angle;
        }
        Vec3f t = unit_if_nonzero(sum);
        if (!finite(t) || !not_zero(t)) t = any_perpendicular(n);
        values.push_back({t.x, t.y, t.z, w});
        return static_cast<uint32_t>(values.size() - 1);
      };
      if (k > kExactSubgroups) {
        row.assign(k, 1);
        const uint32_t id = evaluate(row.data());
        for (const Member& m : members) corner_tangent[3 * m.face + m.corner] = id;
        continue;
      }
      rows.clear();
      row_values.clear();
      row.resize(k);
      for (size_t a = 0; a < k; ++a) {
        for (size_t b = 0; b < k; ++b) {
          row[b] = a == b || members[a].any || members[b].any ||
                   (dot(members[a].os, members[b].os) > threshold && dot(members[a].ot, members[b].ot) > threshold);
        }
        size_t r = 0;
        while (r < row_values.size() && !std::equal(row.begin(), row.end(), rows.begin() + r * k)) ++r;
        if (r == row_values.size()) {
          rows.insert(rows.end(), row.begin(), row.end());
          row_values.push_back(evaluate(row.data()));
        }
        corner_tangent[3 * members[a].face + members[a].corner] = row_values[r];
      }
    }
  }

  // Corners no group reached (zero-uv-area faces): a perpendicular, one per vertex. Corners of
  // degenerate faces copy the first good corner of their vertex, as the reference does.
  std::vector<uint32_t> fallback(nvert, kNone);
  auto fallback_of = [&](size_t c) {
    uint32_t& id = fallback[vertex[c]];
    if (id == kNone) {
      const Vec3f t = any_perpendicular(corner_normal(c));
      values.push_back({t.x, t.y, t.z, 1.f});
      id = static_cast<uint32_t>(values.size() - 1);
    }
    return id;
  };
  std::vector<uint32_t> first_good(nvert, kNone);
  for (size_t c = 0; c < nc; ++c) {
    if (flags[c / 3] & kDegenerate) continue;
    if (corner_tangent[c] == kNone) corner_tangent[c] = fallback_of(c);
    if (first_good[vertex[c]] == kNone) first_good[vertex[c]] = static_cast<uint32_t>(c);
  }
  for (size_t c = 0; c < nc; ++c) {
    if (!(flags[c / 3] & kDegenerate)) continue;
    const uint32_t src = first_good[vertex[c]];
    corner_tangent[c] = src != kNone ? corner_tangent[src] : fallback_of(c);
  }

  mesh.tangent.values = std::move(values);
  mesh.tangent.index.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    mesh.tangent.index[f] = {corner_tangent[3 * f], corner_tangent[3 * f + 1], corner_tangent[3 * f + 2]};
  }
}

}  // namespace texforge
