#include "unwrap/chart.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace texforge::unwrap_impl {
namespace {

uint32_t find(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

std::optional<DiskChart> DiskChart::build(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces,
                                          std::span<const uint32_t> cuts) {
  const uint32_t nf = uint32_t(faces.size());
  if (nf == 0) return std::nullopt;
  // mesh face -> local face
  std::unordered_map<uint32_t, uint32_t> local;
  local.reserve(nf * 2);
  for (uint32_t i = 0; i < nf; ++i) local.emplace(faces[i], i);

  // Half-edge twins inside the chart. A triangle with a repeated vertex has no valid fan.
  std::vector<uint32_t> opp(3 * size_t(nf), kNone);
  for (uint32_t i = 0; i < nf; ++i) {
    const Tri& t = mesh.triangles[faces[i]];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return std::nullopt;
    for (int c = 0; c < 3; ++c) {
      const uint32_t o = topo.opposite[3 * size_t(faces[i]) + c];
      if (o == kNone) continue;
      const uint32_t h = 3 * faces[i] + uint32_t(c);
      if (!cuts.empty() && (std::binary_search(cuts.begin(), cuts.end(), h) || std::binary_search(cuts.begin(), cuts.end(), o)))
        continue;
      auto it = local.find(o / 3);
      if (it != local.end()) opp[3 * size_t(i) + c] = 3 * it->second + o % 3;
    }
  }

  // Local vertices: corners around the same mesh vertex joined across chart-internal edges.
  // Corner (i,c) at vertex t[c]; half-edge h=3i+c goes t[c] -> t[c+1], so its twin o starts at
  // t[c+1]: corner (o/3, o%3) is at t[c+1] and corner (o/3, (o%3+1)%3) is at t[c].
  std::vector<uint32_t> parent(3 * size_t(nf));
  std::iota(parent.begin(), parent.end(), 0u);
  for (uint32_t h = 0; h < 3 * nf; ++h) {
    const uint32_t o = opp[h];
    if (o == kNone || o < h) continue;
    const uint32_t f = h / 3, c = h % 3, g = o / 3, d = o % 3;
    auto unite = [&](uint32_t a, uint32_t b) {
      a = find(parent, a), b = find(parent, b);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    };
    unite(3 * f + c, 3 * g + (d + 1) % 3);
    unite(3 * f + (c + 1) % 3, 3 * g + d);
  }

  DiskChart ch;
  std::vector<uint32_t> corner_vertex(3 * size_t(nf));
  std::vector<uint32_t> root_vertex(3 * size_t(nf), kNone);
  for (uint32_t k = 0; k < 3 * nf; ++k) {
    const uint32_t r = find(parent, k);
    if (root_vertex[r] == kNone) {
      root_vertex[r] = uint32_t(ch.positions_.size());
      const uint32_t mv = mesh.triangles[faces[r / 3]][r % 3];
      ch.mesh_vertex_.push_back(mv);
      ch.positions_.push_back(to_double(mesh.positions[mv]));
    }
    corner_vertex[k] = root_vertex[r];
  }
  const uint32_t nv = uint32_t(ch.positions_.size());
  ch.triangles_.resize(nf);
  ch.mesh_face_.assign(faces.begin(), faces.end());
  for (uint32_t i = 0; i < nf; ++i)
    for (int c = 0; c < 3; ++c) ch.triangles_[i][c] = corner_vertex[3 * i + c];
  // A face whose corners merged into one local vertex (a fold through a non-manifold vertex) is
  // not a disk triangle.
  for (const Tri& t : ch.triangles_)
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return std::nullopt;

  // Edges: interior half-edge pairs count once, boundary half-edges once each.
  uint64_t edges = 0;
  uint32_t boundary_halfedges = 0;
  for (uint32_t h = 0; h < 3 * nf; ++h) {
    if (opp[h] == kNone) {
      ++edges;
      ++boundary_halfedges;
    } else if (opp[h] > h) {
      ++edges;
    }
  }
  if (int64_t(nv) - int64_t(edges) + int64_t(nf) != 1 || boundary_halfedges < 3) return std::nullopt;

  // Boundary: each local vertex on the boundary must start exactly one boundary half-edge (a
  // single fan has one outgoing boundary half-edge), and the half-edges must form one loop.
  std::vector<uint32_t> next_boundary(nv, kNone);
  for (uint32_t h = 0; h < 3 * nf; ++h) {
    if (opp[h] != kNone) continue;
    const uint32_t a = ch.triangles_[h / 3][h % 3], b = ch.triangles_[h / 3][(h % 3 + 1) % 3];
    if (next_boundary[a] != kNone) return std::nullopt;
    next_boundary[a] = b;
  }
  uint32_t start = kNone;
  for (uint32_t v = 0; v < nv && start == kNone; ++v)
    if (next_boundary[v] != kNone) start = v;
  ch.on_boundary_.assign(nv, 0);
  for (uint32_t v = start, steps = 0; steps <= boundary_halfedges; ++steps) {
    ch.boundary_.push_back(v);
    ch.on_boundary_[v] = 1;
    v = next_boundary[v];
    if (v == kNone) return std::nullopt;
    if (v == start) break;
  }
  if (ch.boundary_.size() != boundary_halfedges) return std::nullopt;  // more than one loop

  // Vertex -> faces, and area.
  ch.vf_offsets_.assign(nv + 1, 0);
  for (const Tri& t : ch.triangles_)
    for (uint32_t v : t) ++ch.vf_offsets_[v + 1];
  for (uint32_t v = 0; v < nv; ++v) ch.vf_offsets_[v + 1] += ch.vf_offsets_[v];
  ch.vf_.resize(3 * size_t(nf));
  std::vector<uint32_t> fill(ch.vf_offsets_.begin(), ch.vf_offsets_.end() - 1);
  for (uint32_t f = 0; f < nf; ++f)
    for (uint32_t v : ch.triangles_[f]) ch.vf_[fill[v]++] = f;
  for (const Tri& t : ch.triangles_)
    ch.area_ += 0.5 * length(cross(ch.positions_[t[1]] - ch.positions_[t[0]], ch.positions_[t[2]] - ch.positions_[t[0]]));
  ch.opposite_ = std::move(opp);
  return ch;
}

std::vector<double> corner_angles(const DiskChart& chart) {
  const auto& p = chart.positions();
  std::vector<double> out(3 * size_t(chart.face_count()));
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    const Tri& t = chart.triangles()[f];
    for (int c = 0; c < 3; ++c) {
      const Vec3d a = p[t[(c + 1) % 3]] - p[t[c]], b = p[t[(c + 2) % 3]] - p[t[c]];
      out[3 * size_t(f) + c] = std::atan2(length(cross(a, b)), dot(a, b));
    }
  }
  return out;
}

std::vector<double> corner_cotangents(const DiskChart& chart) {
  const auto& p = chart.positions();
  std::vector<double> out(3 * size_t(chart.face_count()));
  for (uint32_t f = 0; f < chart.face_count(); ++f) {
    const Tri& t = chart.triangles()[f];
    for (int c = 0; c < 3; ++c) {
      const Vec3d a = p[t[(c + 1) % 3]] - p[t[c]], b = p[t[(c + 2) % 3]] - p[t[c]];
      const double s = length(cross(a, b));
      const double cot = s > 0 ? dot(a, b) / s : 1e4;
      out[3 * size_t(f) + c] = std::clamp(cot, -1e4, 1e4);
    }
  }
  return out;
}

}  // namespace texforge::unwrap_impl
