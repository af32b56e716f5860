#include "core/tangents.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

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

// One id per distinct position value.
std::vector<uint32_t> position_ids(const std::vector<Vec3f>& positions) {
  std::vector<uint32_t> ids;
  weld<3>(positions.size(), [&](size_t i, Key<3>& k) {
    const Vec3f p = positions[i];
    if (std::isnan(p.x) || std::isnan(p.y) || std::isnan(p.z)) return false;
    k = {float_word(p.x), float_word(p.y), float_word(p.z)};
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

// Angle at corner c of face f measured in the plane of n (the reference's weight), with one
// square root for both edge lengths.
float corner_angle(const Vec3f p[3], int c, Vec3f n) {
  const Vec3f v1 = project(p[(c + 2) % 3] - p[c], n);
  const Vec3f v2 = project(p[(c + 1) % 3] - p[c], n);
  const float l2 = dot(v1, v1) * dot(v2, v2);
  if (!(l2 > 0.f)) return static_cast<float>(std::acos(0.0));  // as the reference: zero vectors give cos 0
  const float cs = std::clamp(dot(v1, v2) / std::sqrt(l2), -1.f, 1.f);
  return std::acos(cs);
}

// Each face's unit normal and corner angles (valid = 0 for a face without a normal: zero area or
// not finite), faces in parallel: the costly part on a 2M-triangle scan, and per face the same
// bits as a serial pass.
struct FaceGeometry {
  std::vector<Vec3d> normal;
  std::vector<std::array<double, 3>> angle;
  std::vector<uint8_t> valid;
};

FaceGeometry face_geometry(const Mesh& mesh) {
  const size_t nf = mesh.triangles.size();
  FaceGeometry g{std::vector<Vec3d>(nf, Vec3d{0, 0, 0}), std::vector<std::array<double, 3>>(nf, {0, 0, 0}),
                 std::vector<uint8_t>(nf, 0)};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nf, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f < r.end(); ++f) {
      const Tri& t = mesh.triangles[f];
      const Vec3d p[3] = {to_double(mesh.positions[t[0]]), to_double(mesh.positions[t[1]]),
                          to_double(mesh.positions[t[2]])};
      const Vec3d c = cross(p[1] - p[0], p[2] - p[0]);
      const double len = length(c);
      if (!(len > 0) || !std::isfinite(len)) continue;
      g.normal[f] = c * (1.0 / len);
      g.valid[f] = 1;
      for (int k = 0; k < 3; ++k) {
        const Vec3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
        // atan2(|a x b|, a.b) is accurate at any angle, unlike acos of a normalized dot.
        g.angle[f][size_t(k)] = std::atan2(length(cross(a, b)), dot(a, b));
      }
    }
  });
  return g;
}

}  // namespace

void compute_normals(Mesh& mesh) {
  const size_t nv = mesh.positions.size(), nf = mesh.triangles.size();
  std::vector<Vec3d> sum(nv, Vec3d{0, 0, 0});
  std::vector<uint32_t> first_face(nv, kNone);  // first valid face around each position
  // Faces in parallel, then the sums in face order: the same bits as one serial pass.
  const FaceGeometry g = face_geometry(mesh);
  const std::vector<Vec3d>& face_normal = g.normal;
  const std::vector<std::array<double, 3>>& angles = g.angle;
  const std::vector<uint8_t>& valid = g.valid;
  uint32_t first_valid = kNone;
  for (size_t f = 0; f < nf; ++f) {
    if (!valid[f]) continue;
    const Tri& t = mesh.triangles[f];
    const Vec3d n = face_normal[f];
    if (first_valid == kNone) first_valid = static_cast<uint32_t>(f);
    for (int k = 0; k < 3; ++k) {
      sum[t[k]] = sum[t[k]] + n * angles[f][size_t(k)];
      if (first_face[t[k]] == kNone) first_face[t[k]] = static_cast<uint32_t>(f);
    }
  }
  const Vec3d fallback = first_valid == kNone ? Vec3d{0, 0, 1} : face_normal[first_valid];
  std::vector<Vec3f> values(nv);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 8192), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t v = r.begin(); v < r.end(); ++v) {
      const double len = length(sum[v]);
      Vec3d n;
      if (len > 1e-12 && std::isfinite(len)) {
        n = sum[v] * (1.0 / len);
      } else {
        n = first_face[v] == kNone ? fallback : face_normal[first_face[v]];
      }
      values[v] = {static_cast<float>(n.x), static_cast<float>(n.y), static_cast<float>(n.z)};
    }
  });
  mesh.normal.values = std::move(values);
  mesh.normal.index = mesh.triangles;
}

CornerAttribute<Vec3f> crease_normals(const Mesh& mesh, double crease_degrees) {
  const size_t nf = mesh.triangles.size();
  CornerAttribute<Vec3f> out;
  if (nf == 0) return out;
  const std::vector<uint32_t> pid = position_ids(mesh.positions);
  const FaceGeometry g = face_geometry(mesh);
  const std::vector<Vec3d>& face_normal = g.normal;
  const std::vector<uint8_t>& valid = g.valid;
  const std::vector<std::array<double, 3>>& angle = g.angle;
  // Union-find over corners (3f + k).
  std::vector<uint32_t> parent(3 * nf);
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = uint32_t(i);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto join = [&](uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  // Edges by welded endpoint ids, sorted so faces sharing an edge are adjacent.
  struct Edge {
    uint64_t key;
    uint32_t face;
    uint8_t k;  // the edge runs from corner k to corner k+1
  };
  std::vector<Edge> edges;
  edges.reserve(3 * nf);
  for (size_t f = 0; f < nf; ++f) {
    if (!valid[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = pid[mesh.triangles[f][k]], b = pid[mesh.triangles[f][(k + 1) % 3]];
      if (a == b) continue;
      edges.push_back({uint64_t(std::min(a, b)) << 32 | std::max(a, b), uint32_t(f), uint8_t(k)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.key < y.key || (x.key == y.key && x.face < y.face); });
  const double cos_crease = std::cos(crease_degrees * std::numbers::pi / 180.0);
  auto corner_of = [&](uint32_t f, uint32_t position_id) -> uint32_t {
    for (uint32_t k = 0; k < 3; ++k)
      if (pid[mesh.triangles[f][k]] == position_id) return 3 * f + k;
    return kNone;
  };
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    const uint32_t a = uint32_t(edges[i].key >> 32), b = uint32_t(edges[i].key);
    for (size_t x = i; x < j && j - i <= 8; ++x)
      for (size_t y = x + 1; y < j; ++y) {
        const uint32_t f = edges[x].face, g = edges[y].face;
        if (f == g || dot(face_normal[f], face_normal[g]) < cos_crease) continue;
        join(corner_of(f, a), corner_of(g, a));
        join(corner_of(f, b), corner_of(g, b));
      }
    i = j;
  }
  // Sum per group root, then one value per group.
  std::vector<Vec3d> sum(3 * nf, Vec3d{0, 0, 0});
  for (size_t c = 0; c < 3 * nf; ++c)
    if (valid[c / 3]) {
      const uint32_t r = find(uint32_t(c));
      sum[r] = sum[r] + face_normal[c / 3] * angle[c / 3][c % 3];
    }
  Vec3d fallback{0, 0, 1};
  for (size_t f = 0; f < nf; ++f)
    if (valid[f]) { fallback = face_normal[f]; break; }
  std::vector<uint32_t> value_of(3 * nf, kNone);
  out.index.resize(nf);
  for (size_t c = 0; c < 3 * nf; ++c) {
    const size_t f = c / 3;
    const uint32_t r = valid[f] ? find(uint32_t(c)) : uint32_t(c);
    if (value_of[r] == kNone) {
      const double len = length(sum[r]);
      const Vec3d n = valid[f] ? (len > 1e-12 && std::isfinite(len) ? sum[r] * (1.0 / len) : face_normal[f]) : fallback;
      value_of[r] = uint32_t(out.values.size());
      out.values.push_back({float(n.x), float(n.y), float(n.z)});
    }
    out.index[f][c % 3] = value_of[r];
  }
  return out;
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

  // Corners welded into vertices: bucketed by position value (counting sort), then numbered by
  // (normal, uv) value within each bucket. Values compare as floats (so -0 == 0, NaN != NaN).
  // Normals are used as exported.
  const std::vector<uint32_t> pos_id = position_ids(mesh.positions);
  auto corner_position = [&](size_t c) { return mesh.positions[mesh.triangles[c / 3][c % 3]]; };
  auto corner_normal = [&](size_t c) { return export_normal(mesh.normal.values[mesh.normal.index[c / 3][c % 3]]); };
  auto corner_uv = [&](size_t c) { return mesh.uv.values[mesh.uv.index[c / 3][c % 3]]; };
  // Scratch memory shared by the welding and the edge matching (fresh pages are not free).
  struct Slot {
    uint64_t key;
    uint32_t corner;
  };
  std::vector<Slot> scratch;
  std::vector<uint32_t> vertex(nc, kNone);  // welded vertex of each corner
  uint32_t nvert = 0;
  {
    uint32_t npos = 0;
    for (uint32_t id : pos_id) npos = std::max(npos, id + 1);
    std::vector<uint32_t> start(size_t(npos) + 1, 0);
    for (const Tri& t : mesh.triangles) {
      for (uint32_t p : t) ++start[pos_id[p] + 1];
    }
    for (size_t p = 0; p < npos; ++p) start[p + 1] += start[p];
    // Corners grouped by position (ascending within a group), with a hash of their normal and uv
    // values: only corners whose hashes agree are compared.
    std::vector<Slot>& bucket = scratch;
    bucket.resize(nc);
    {
      std::vector<uint32_t> fill(start.begin(), start.end() - 1);
      for (size_t c = 0; c < nc; ++c) {
        const Vec3f n = corner_normal(c);
        const Vec2f t = corner_uv(c);
        const Key<5> k{float_word(n.x), float_word(n.y), float_word(n.z), float_word(t.x), float_word(t.y)};
        bucket[fill[pos_id[mesh.triangles[c / 3][c % 3]]]++] = {hash_key<5>(k), static_cast<uint32_t>(c)};  // key: the hash
      }
    }
    auto same = [&](const Slot& a, const Slot& b) {
      return a.key == b.key && corner_normal(a.corner) == corner_normal(b.corner) && corner_uv(a.corner) == corner_uv(b.corner);
    };
    for (size_t p = 0; p < npos; ++p) {
      Slot* first = bucket.data() + start[p];
      Slot* last = bucket.data() + start[p + 1];
      if (last - first > 32) {  // a busy position: sort so that equal values are neighbours
        std::sort(first, last, [](const Slot& a, const Slot& b) { return a.key != b.key ? a.key < b.key : a.corner < b.corner; });
      }
      // Each corner takes the vertex of the first earlier corner (of its hash run) with its values.
      Slot* run = first;
      for (Slot* it = first; it != last; ++it) {
        if (last - first > 32 && it->key != run->key) run = it;
        Slot* match = last - first > 32 ? run : first;
        while (match != it && !same(*match, *it)) ++match;
        vertex[it->corner] = match == it ? nvert++ : vertex[match->corner];
      }
    }
  }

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
    auto to = [&](uint32_t e) { return vertex[e - e % 3 + (e % 3 + 1) % 3]; };
    std::vector<uint32_t> start(size_t(nvert) + 1, 0);
    for (uint32_t e = 0; e < nc; ++e) {
      if (!(flags[e / 3] & kDegenerate)) ++start[std::min(vertex[e], to(e)) + 1];
    }
    for (size_t v = 0; v < nvert; ++v) start[v + 1] += start[v];
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    // An edge: key = its larger vertex, corner = 3f+i for edge i of face f (vertex[e] -> to(e)).
    std::vector<Slot>& edges = scratch;
    edges.resize(start[nvert]);
    for (uint32_t e = 0; e < nc; ++e) {
      if (flags[e / 3] & kDegenerate) continue;
      const uint32_t a = vertex[e], b = to(e);
      edges[fill[std::min(a, b)]++] = {std::max(a, b), e};
    }
    for (size_t v = 0; v < nvert; ++v) {
      Slot* first = edges.data() + start[v];
      Slot* last = edges.data() + start[v + 1];
      // Sort by (larger vertex, corner): corners ascend with the face, as the reference's runs do.
      auto less = [](const Slot& x, const Slot& y) { return x.key != y.key ? x.key < y.key : x.corner < y.corner; };
      if (last - first > 16) {
        std::sort(first, last, less);
      } else {
        for (Slot* x = first + 1; x < last; ++x) {
          for (Slot* y = x; y > first && less(*y, *(y - 1)); --y) std::swap(*y, *(y - 1));
        }
      }
      for (Slot* run = first; run != last;) {
        Slot* run_end = run + 1;
        while (run_end != last && run_end->key == run->key) ++run_end;
        for (Slot* x = run; x + 1 < run_end; ++x) {
          const uint32_t fa = x->corner / 3, ea = x->corner % 3;
          if (neighbor[fa][ea] != kNone) continue;
          for (Slot* y = x + 1; y != run_end; ++y) {
            const uint32_t fb = y->corner / 3, eb = y->corner % 3;
            if (vertex[x->corner] == to(y->corner) && neighbor[fb][eb] == kNone) {  // opposite directions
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
  scratch = {};

  // Groups: around each vertex, faces reached through edges incident to it, with the group's
  // orientation. A depth-first walk in the reference's order (left neighbour, then right),
  // which decides the orientation a group-with-anything face takes. Each group gets its tangent
  // (per sub-group where the reference splits one) as soon as it is complete: its member faces
  // add their dP/du projected onto the vertex normal's plane, weighted by their corner angle.
  std::vector<Vec4f> values;
  values.reserve(nvert + nvert / 8);
  std::vector<Tri> out(nf, Tri{kNone, kNone, kNone});  // the tangent index triples
  auto corner_tangent = [&](size_t c) -> uint32_t& { return out[c / 3][c % 3]; };
  constexpr uint32_t kPending = kNone - 1;  // in a group whose tangent is not known yet
  {
    constexpr size_t kExactSubgroups = 64;  // the exact split costs O(k^3) for k faces
    struct Member {
      uint32_t face;
      uint8_t corner;
      bool any;
      Vec3f os;  // projected, normalized when non-zero
      Vec3f ot;  // projected (normalized only where sub-groups are compared)
      float angle;
    };
    std::vector<uint32_t> faces, stack;
    std::vector<Member> members;
    std::vector<uint8_t> rows;         // membership row of each distinct sub-group
    std::vector<uint32_t> row_values;  // its tangent value
    std::vector<uint8_t> row;
    // The reference's default angular threshold, 180 degrees: only exactly opposite frames split.
    const float threshold = static_cast<float>(std::cos((180.0f * std::numbers::pi_v<float>) / 180.0f));

    auto evaluate_group = [&](uint32_t v, Vec3f n, float w) {
      if (faces.size() > 16) {
        std::sort(faces.begin(), faces.end());
      } else {
        for (size_t x = 1; x < faces.size(); ++x) {
          for (size_t y = x; y > 0 && faces[y] < faces[y - 1]; --y) std::swap(faces[y], faces[y - 1]);
        }
      }
      members.clear();
      for (uint32_t f : faces) {
        int c = 0;
        while (vertex[3 * f + c] != v) ++c;
        const Vec3f p[3] = {corner_position(3 * f), corner_position(3 * f + 1), corner_position(3 * f + 2)};
        const bool any = (flags[f] & kGroupWithAny) != 0;
        members.push_back({f, static_cast<uint8_t>(c), any, unit_if_nonzero(project(frame[f].os, n)),
                           project(frame[f].ot, n), any ? 0.f : corner_angle(p, c, n)});
      }
      const size_t k = members.size();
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
      // One sub-group when every frame lies well inside the half-space of one member's frame: no
      // two of them can then be opposite (their angle is < 180 - 0.11 degrees). Else, as the
      // reference: each face's members are those not opposite it, one tangent per distinct set.
      bool whole = k > kExactSubgroups;
      if (!whole) {
        const Member* ref = &members[0];
        while (ref->any) ++ref;  // a group starts from a face with a frame
        const float ref_ot2 = dot(ref->ot, ref->ot);
        whole = true;
        for (const Member& m : members) {
          const float d = dot(m.ot, ref->ot);  // ot is not normalized: cos > 1e-3 as d^2 > 1e-6 |a|^2 |b|^2
          if (!m.any && !(dot(m.os, ref->os) > 1e-3f && d > 0.f && d * d > 1e-6f * ref_ot2 * dot(m.ot, m.ot))) {
            whole = false;
            break;
          }
        }
      }
      if (whole) {
        row.assign(k, 1);
        const uint32_t id = evaluate(row.data());
        for (const Member& m : members) corner_tangent(3 * m.face + m.corner) = id;
        return;
      }
      for (Member& m : members) m.ot = unit_if_nonzero(m.ot);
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
        corner_tangent(3 * members[a].face + members[a].corner) = row_values[r];
      }
    };

    for (size_t f = 0; f < nf; ++f) {
      if (flags[f] & (kDegenerate | kGroupWithAny)) continue;
      for (int i = 0; i < 3; ++i) {
        if (corner_tangent(3 * f + i) != kNone) continue;
        const uint32_t v = vertex[3 * f + i];
        const uint8_t orient = flags[f] & kOrientPreserving;
        corner_tangent(3 * f + i) = kPending;
        faces.assign(1, static_cast<uint32_t>(f));
        stack.assign({neighbor[f][(i + 2) % 3], neighbor[f][i]});
        while (!stack.empty()) {
          const uint32_t t = stack.back();
          stack.pop_back();
          if (t == kNone) continue;
          int j = 0;
          while (j < 3 && vertex[3 * t + j] != v) ++j;
          if (j == 3 || corner_tangent(3 * t + j) != kNone) continue;
          if ((flags[t] & kGroupWithAny) && out[t] == Tri{kNone, kNone, kNone}) {
            flags[t] = static_cast<uint8_t>((flags[t] & ~kOrientPreserving) | orient);
          }
          if ((flags[t] & kOrientPreserving) != orient) continue;
          corner_tangent(3 * t + j) = kPending;
          faces.push_back(t);
          stack.push_back(neighbor[t][(j + 2) % 3]);
          stack.push_back(neighbor[t][j]);
        }
        evaluate_group(v, corner_normal(3 * f + i), orient ? 1.f : -1.f);
      }
    }
  }

  // Corners no group reached (zero-uv-area faces): a perpendicular, one per vertex. Corners of
  // degenerate faces copy the first good corner of their vertex, as the reference does.
  std::vector<uint32_t> fallback;  // per vertex, allocated when first needed
  auto fallback_of = [&](size_t c) {
    if (fallback.empty()) fallback.assign(nvert, kNone);
    uint32_t& id = fallback[vertex[c]];
    if (id == kNone) {
      const Vec3f t = any_perpendicular(corner_normal(c));
      values.push_back({t.x, t.y, t.z, 1.f});
      id = static_cast<uint32_t>(values.size() - 1);
    }
    return id;
  };
  bool degenerate = false;
  for (size_t c = 0; c < nc; ++c) {
    if (flags[c / 3] & kDegenerate) {
      degenerate = true;
    } else if (corner_tangent(c) == kNone) {
      corner_tangent(c) = fallback_of(c);
    }
  }
  if (degenerate) {
    std::vector<uint32_t> first_good(nvert, kNone);
    for (size_t c = 0; c < nc; ++c) {
      if (!(flags[c / 3] & kDegenerate) && first_good[vertex[c]] == kNone) first_good[vertex[c]] = static_cast<uint32_t>(c);
    }
    for (size_t c = 0; c < nc; ++c) {
      if (!(flags[c / 3] & kDegenerate)) continue;
      const uint32_t src = first_good[vertex[c]];
      corner_tangent(c) = src != kNone ? corner_tangent(src) : fallback_of(c);
    }
  }
  mesh.tangent.values = std::move(values);
  mesh.tangent.index = std::move(out);
}

}  // namespace texforge
