// paint_segment: a pattern laid on one segment's flattened surface (see edit.hpp).
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numbers>
#include <numeric>
#include <unordered_map>

#include "core/error.hpp"
#include "edit/edit.hpp"
#include "raster/texels.hpp"
#include "topology/topology.hpp"
#include "unwrap/surface.hpp"

namespace texforge {

namespace {

constexpr Vec3d kUp{0, 1, 0};
constexpr Vec3d kFallbackUp{0, 0, -1};

Vec2d rotate(Vec2d v, double c, double s) { return {c * v.x - s * v.y, s * v.x + c * v.y}; }

struct FaceGeom {
  Vec3d p0, e1, e2;
  double area;
};
FaceGeom face_geom(const Mesh& m, uint32_t f) {
  const Tri& t = m.triangles[f];
  const Vec3d p0 = to_double(m.positions[t[0]]);
  const Vec3d e1 = to_double(m.positions[t[1]]) - p0, e2 = to_double(m.positions[t[2]]) - p0;
  return {p0, e1, e2, 0.5 * length(cross(e1, e2))};
}

// The flat image (through the face's 3D -> 2D linear map) of the tangential part of `dir`, times
// the face area; {0,0} on a degenerate face.
Vec2d flat_direction(const FaceGeom& g, const std::array<Vec2d, 3>& q, Vec3d dir) {
  const Vec3d n = normalized(cross(g.e1, g.e2));
  const Vec3d t = dir - n * dot(dir, n);
  const double a11 = dot(g.e1, g.e1), a12 = dot(g.e1, g.e2), a22 = dot(g.e2, g.e2);
  const double det = a11 * a22 - a12 * a12;
  if (!(det > 0)) return {0, 0};
  const double r1 = dot(t, g.e1), r2 = dot(t, g.e2);
  const double a = (a22 * r1 - a12 * r2) / det, b = (a11 * r2 - a12 * r1) / det;
  return ((q[1] - q[0]) * a + (q[2] - q[0]) * b) * g.area;
}

// Union-find over the uv indices of `faces`: their UV charts, as lists of faces.
std::vector<std::vector<uint32_t>> uv_pieces(const Mesh& m, const std::vector<uint32_t>& faces) {
  std::vector<uint32_t> parent(m.uv.values.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (uint32_t f : faces) {
    const Tri& t = m.uv.index[f];
    const uint32_t a = find(t[0]);
    parent[find(t[1])] = a;
    parent[find(t[2])] = a;
  }
  std::vector<int32_t> id(parent.size(), -1);
  std::vector<std::vector<uint32_t>> out;
  for (uint32_t f : faces) {
    const uint32_t r = find(m.uv.index[f][0]);
    if (id[r] < 0) {
      id[r] = int32_t(out.size());
      out.emplace_back();
    }
    out[id[r]].push_back(f);
  }
  return out;
}

std::vector<std::array<Vec2d, 3>> scaled_uv(const Mesh& m, const std::vector<uint32_t>& faces) {
  double a3 = 0, auv = 0;
  std::vector<std::array<Vec2d, 3>> out(faces.size());
  for (size_t i = 0; i < faces.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const Vec2f u = m.uv.at(faces[i], c);
      out[i][c] = {u.x, u.y};
    }
    a3 += face_geom(m, faces[i]).area;
    auv += 0.5 * std::abs(cross(out[i][1] - out[i][0], out[i][2] - out[i][0]));
  }
  const double k = auv > 0 && a3 > 0 ? std::sqrt(a3 / auv) : 1.0;
  for (auto& q : out)
    for (Vec2d& p : q) p = p * k;
  return out;
}

// Turns a piece so that the world up (or the fallback) points to +y, and moves its centroid to
// the projection of its 3D centroid on the segment's frame (e_u, e_v).
void orient_and_place(const Mesh& m, const std::vector<uint32_t>& faces, std::vector<std::array<Vec2d, 3>>& flat,
                      Vec3d e_u, Vec3d e_v) {
  Vec2d up{0, 0}, alt{0, 0};
  double area = 0;
  for (size_t i = 0; i < faces.size(); ++i) {
    const FaceGeom g = face_geom(m, faces[i]);
    up = up + flat_direction(g, flat[i], kUp);
    alt = alt + flat_direction(g, flat[i], kFallbackUp);
    area += g.area;
  }
  // |up| is the area-weighted mean of the projected length; near-horizontal pieces use -Z.
  const Vec2d d = std::hypot(up.x, up.y) >= 0.2 * area ? up : alt;
  const double phi = std::hypot(d.x, d.y) > 0 ? std::atan2(d.y, d.x) : std::numbers::pi / 2;
  const double c = std::cos(std::numbers::pi / 2 - phi), s = std::sin(std::numbers::pi / 2 - phi);
  Vec2d centroid{0, 0};
  Vec3d c3{0, 0, 0};
  for (size_t i = 0; i < faces.size(); ++i) {
    for (Vec2d& p : flat[i]) p = rotate(p, c, s);
    const FaceGeom g = face_geom(m, faces[i]);
    centroid = centroid + (flat[i][0] + flat[i][1] + flat[i][2]) * (g.area / 3.0);
    c3 = c3 + (g.p0 * 3.0 + g.e1 + g.e2) * (g.area / 3.0);
  }
  if (!(area > 0)) return;
  centroid = centroid * (1.0 / area);
  c3 = c3 * (1.0 / area);
  const Vec2d shift = Vec2d{dot(c3, e_u), dot(c3, e_v)} - centroid;
  for (auto& q : flat)
    for (Vec2d& p : q) p = p + shift;
}

// Singular values (s1 >= s2) of the map from face g (in an orthonormal frame of its plane) to the
// 2-D points t; its entries for the pattern's up direction: the surface direction (3D) that maps to
// +y. {0, 0} on a degenerate face.
struct FaceJacobian {
  double s1 = 0, s2 = 0;
  Vec3d up{0, 0, 0};
};
FaceJacobian face_jacobian(const FaceGeom& g, const Vec2d t[3]) {
  FaceJacobian out;
  const double l1 = length(g.e1);
  if (!(g.area > 0) || !(l1 > 0)) return out;
  const Vec3d xh = g.e1 * (1.0 / l1);
  const Vec3d yh = normalized(g.e2 - xh * dot(g.e2, xh));
  const double p1x = l1, p2x = dot(g.e2, xh), p2y = dot(g.e2, yh);
  if (!(p2y > 0)) return out;
  const Vec2d d1 = t[1] - t[0], d2 = t[2] - t[0];
  // J (p1x, 0) = d1, J (p2x, p2y) = d2.
  const double j11 = d1.x / p1x, j21 = d1.y / p1x;
  const double j12 = (d2.x - j11 * p2x) / p2y, j22 = (d2.y - j21 * p2x) / p2y;
  const double fro = j11 * j11 + j12 * j12 + j21 * j21 + j22 * j22;
  const double sdet = j11 * j22 - j12 * j21;
  const double disc = std::sqrt(std::max(0.0, fro * fro / 4 - sdet * sdet));
  out.s1 = std::sqrt(fro / 2 + disc);
  out.s2 = std::sqrt(std::max(0.0, fro / 2 - disc));
  if (sdet != 0) out.up = xh * (-j12 / sdet) + yh * (j11 / sdet);  // J^-1 (0, 1)
  return out;
}

// Area-weighted mean of s1 / s2 of a flattening (1 = conformal).
double mean_aspect(const Mesh& m, const std::vector<uint32_t>& faces, const std::vector<std::array<Vec2d, 3>>& flat) {
  double sum = 0, w = 0;
  for (size_t i = 0; i < faces.size(); ++i) {
    const FaceGeom g = face_geom(m, faces[i]);
    const Vec2d t[3] = {flat[i][0], flat[i][1], flat[i][2]};
    const FaceJacobian j = face_jacobian(g, t);
    if (!(j.s2 > 0)) continue;
    sum += j.s1 / j.s2 * g.area;
    w += g.area;
  }
  return w > 0 ? sum / w : 1.0;
}

float overlay(float a, float b) { return a <= 0.5f ? 2.f * a * b : 1.f - 2.f * (1.f - a) * (1.f - b); }

// Pattern as linear RGBA floats.
std::vector<std::array<float, 4>> linear_pattern(const Image& p) {
  std::vector<std::array<float, 4>> out(size_t(p.width) * p.height);
  float lut[256];
  for (int k = 0; k < 256; ++k) lut[k] = srgb_to_linear(float(k) / 255.f);
  const bool srgb = p.color_space == ColorSpace::srgb;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      float v[4] = {0, 0, 0, 1};
      for (int c = 0; c < p.channels; ++c) {
        const size_t i = size_t(x) * p.channels + c;
        float raw;
        if (p.type == PixelType::u8) raw = p.row<uint8_t>(y)[i] / 255.f;
        else if (p.type == PixelType::u16) raw = p.row<uint16_t>(y)[i] / 65535.f;
        else raw = p.row<float>(y)[i];
        const bool alpha = (p.channels == 2 && c == 1) || (p.channels == 4 && c == 3);
        if (!alpha && srgb) raw = p.type == PixelType::u8 ? lut[p.row<uint8_t>(y)[i]] : srgb_to_linear(std::clamp(raw, 0.f, 1.f));
        v[alpha ? 3 : c] = std::clamp(raw, 0.f, 1.f);
      }
      if (p.channels <= 2) v[1] = v[2] = v[0];
      out[size_t(y) * p.width + x] = {v[0], v[1], v[2], v[3]};
    }
  return out;
}

double weighted_percentile(std::vector<std::pair<double, double>> vw, double q) {
  if (vw.empty()) return 0;
  std::sort(vw.begin(), vw.end());
  double total = 0;
  for (auto& [v, w] : vw) total += w;
  double acc = 0;
  for (auto& [v, w] : vw) {
    acc += w;
    if (acc >= q * total) return v;
  }
  return vw.back().first;
}

}  // namespace

std::string_view paint_mode_name(PaintMode m) {
  switch (m) {
    case PaintMode::replace: return "replace";
    case PaintMode::multiply: return "multiply";
    case PaintMode::overlay: return "overlay";
  }
  return "?";
}
std::string_view paint_fit_name(PaintFit f) {
  switch (f) {
    case PaintFit::contain: return "contain";
    case PaintFit::cover: return "cover";
    case PaintFit::tile: return "tile";
  }
  return "?";
}

SegmentFlattening flatten_segment(const Mesh& mesh, uint32_t segment, PaintSpace space, double max_aspect,
                                  bool whole_segment) {
  if (mesh.uv.empty()) throw Error("mesh has no UVs (unwrap it first)");
  if (mesh.face_segment.size() != mesh.triangles.size() || mesh.segments.empty())
    throw Error("mesh has no segments (unwrap --charts segments or --labels makes them)");
  if (segment >= mesh.segments.size()) throw Error("segment " + std::to_string(segment) + " does not exist");
  SegmentFlattening out;
  for (uint32_t f = 0; f < mesh.triangles.size(); ++f)
    if (mesh.face_segment[f] == int32_t(segment)) out.faces.push_back(f);
  if (out.faces.empty()) throw Error("segment '" + mesh.segments[segment].name + "' has no faces");
  std::vector<std::vector<uint32_t>> pieces = uv_pieces(mesh, out.faces);
  out.charts = uint32_t(pieces.size());
  if (space == PaintSpace::uv) {
    out.flat = scaled_uv(mesh, out.faces);
    return out;
  }

  // The segment's frame: mean normal, world up projected on its plane.
  Vec3d n{0, 0, 0};
  for (uint32_t f : out.faces) {
    const FaceGeom g = face_geom(mesh, f);
    n = n + cross(g.e1, g.e2);
  }
  n = normalized(n);
  Vec3d e_v = kUp - n * dot(kUp, n);
  if (length(e_v) < 0.2) e_v = kFallbackUp - n * dot(kFallbackUp, n);
  if (length(e_v) < 1e-9) e_v = {0, 1, 0};
  e_v = normalized(e_v);
  Vec3d e_u = cross(e_v, n);
  if (length(e_u) < 1e-9) e_u = {1, 0, 0};
  e_u = normalized(e_u);

  const Topology topo = build_topology(mesh);
  std::vector<std::array<Vec2d, 3>> whole;
  if (whole_segment) whole = flatten_faces(mesh, topo, out.faces);
  if (!whole.empty()) out.whole_aspect = mean_aspect(mesh, out.faces, whole);
  if (!whole.empty() && out.whole_aspect <= max_aspect) {
    out.whole = true;
    out.flat = std::move(whole);
    orient_and_place(mesh, out.faces, out.flat, e_u, e_v);
    return out;
  }
  std::vector<int32_t> slot(mesh.triangles.size(), -1);
  for (size_t i = 0; i < out.faces.size(); ++i) slot[out.faces[i]] = int32_t(i);
  out.flat.resize(out.faces.size());
  std::vector<double> piece_area(pieces.size(), 0.0);
  for (size_t k = 0; k < pieces.size(); ++k) {
    const std::vector<uint32_t>& piece = pieces[k];
    std::vector<std::array<Vec2d, 3>> flat = flatten_faces(mesh, topo, piece);
    if (flat.empty()) flat = scaled_uv(mesh, piece);  // a chart the flattening cannot take: its own UVs
    orient_and_place(mesh, piece, flat, e_u, e_v);
    for (size_t i = 0; i < piece.size(); ++i) {
      out.flat[slot[piece[i]]] = flat[i];
      piece_area[k] += face_geom(mesh, piece[i]).area;
    }
  }
  // Translations that continue the pattern across the seams between the pieces (rotations stay
  // the up rule's): from the largest piece, greedily the unplaced piece sharing most vertices with
  // the placed ones moves by the mean offset of those vertices.
  auto vertex_points = [&](size_t k) {
    std::unordered_map<uint32_t, std::pair<Vec2d, int>> pts;
    for (uint32_t f : pieces[k])
      for (int c = 0; c < 3; ++c) {
        auto& [p, n] = pts[mesh.triangles[f][c]];
        p = p + out.flat[slot[f]][c];
        ++n;
      }
    for (auto& [v, pn] : pts) pn.first = pn.first * (1.0 / pn.second);
    return pts;
  };
  std::vector<std::unordered_map<uint32_t, std::pair<Vec2d, int>>> pts(pieces.size());
  for (size_t k = 0; k < pieces.size(); ++k) pts[k] = vertex_points(k);
  std::unordered_map<uint32_t, Vec2d> placed;
  std::vector<uint8_t> done(pieces.size(), 0);
  for (size_t round = 0; round < pieces.size(); ++round) {
    size_t best = pieces.size();
    size_t best_shared = 0;
    if (placed.empty()) {
      best = size_t(std::max_element(piece_area.begin(), piece_area.end()) - piece_area.begin());
    } else {
      for (size_t k = 0; k < pieces.size(); ++k) {
        if (done[k]) continue;
        size_t shared = 0;
        for (auto& [v, pn] : pts[k]) shared += placed.count(v);
        if (shared > best_shared) best_shared = shared, best = k;
      }
      if (best == pieces.size()) break;  // the rest touches no placed piece: centroid placement
    }
    Vec2d shift{0, 0};
    if (best_shared > 0) {
      for (auto& [v, pn] : pts[best])
        if (auto it = placed.find(v); it != placed.end()) shift = shift + (it->second - pn.first);
      shift = shift * (1.0 / double(best_shared));
      for (uint32_t f : pieces[best])
        for (Vec2d& q : out.flat[slot[f]]) q = q + shift;
    }
    done[best] = 1;
    for (auto& [v, pn] : pts[best]) placed.emplace(v, pn.first + shift);
  }
  return out;
}

PaintResult paint_segment(const Mesh& mesh, const Image& texture, uint32_t segment, const Image& pattern,
                          const PaintOptions& o) {
  if (texture.empty() || (texture.channels != 3 && texture.channels != 4) ||
      (texture.type != PixelType::u8 && texture.type != PixelType::u16))
    throw Error("base colour texture must be an 8- or 16-bit RGB or RGBA image");
  if (pattern.empty()) throw Error("pattern image is empty");
  if (!(o.scale >= 0) || !std::isfinite(o.scale)) throw Error("scale must be a finite number >= 0");
  if (!std::isfinite(o.rotate_deg)) throw Error("rotate must be a finite angle in degrees");
  if (!std::isfinite(o.offset_uv.x) || !std::isfinite(o.offset_uv.y)) throw Error("offset must be two finite numbers");
  if (o.grid < 1 || o.grid > 8) throw Error("grid must be in 1..8");
  if (o.gutter < 0) throw Error("gutter must be >= 0");

  if (!(o.max_aspect >= 1)) throw Error("max aspect must be >= 1");
  const SegmentFlattening fl = flatten_segment(mesh, segment, o.space, o.max_aspect, o.whole_segment);
  PaintResult res;
  PaintReport& r = res.report;
  r.segment = segment;
  r.segment_name = mesh.segments[segment].name;
  r.faces = uint32_t(fl.faces.size());
  r.charts = fl.charts;
  r.whole = fl.whole;
  r.whole_aspect = fl.whole_aspect;
  Vec2d lo{1e300, 1e300}, hi{-1e300, -1e300};
  for (size_t i = 0; i < fl.faces.size(); ++i) {
    r.area += face_geom(mesh, fl.faces[i]).area;
    for (const Vec2d& p : fl.flat[i]) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  }
  const double bw = hi.x - lo.x, bh = hi.y - lo.y;
  r.flat_size = {bw, bh};
  const double aspect = double(pattern.width) / pattern.height;
  double tw = 0;
  switch (o.fit) {
    case PaintFit::tile: tw = o.scale > 0 ? o.scale : std::min(bw, bh) / 4; break;
    case PaintFit::contain: tw = std::min(bw, bh * aspect) * (o.scale > 0 ? o.scale : 1.0); break;
    case PaintFit::cover: tw = std::max(bw, bh * aspect) * (o.scale > 0 ? o.scale : 1.0); break;
  }
  if (!(tw > 0)) throw Error("segment '" + r.segment_name + "' has no area to paint");
  const double th = tw / aspect;
  r.tile_size = {tw, th};
  const Vec2d centre{(lo.x + hi.x) / 2, (lo.y + hi.y) / 2};
  const double theta = o.rotate_deg * std::numbers::pi / 180;
  const double rc = std::cos(-theta), rs = std::sin(-theta);
  // Flat point -> pattern coordinates (1 = one pattern width / height; y up).
  auto pattern_coord = [&](Vec2d q) {
    const Vec2d d = rotate(q - centre, rc, rs);
    return Vec2d{d.x / tw + 0.5 - o.offset_uv.x, d.y / th + 0.5 - o.offset_uv.y};
  };

  const int W = texture.width, H = texture.height;
  const int pw = pattern.width, ph = pattern.height;
  const std::vector<std::array<float, 4>> pat = linear_pattern(pattern);
  const bool tile = o.fit == PaintFit::tile;
  // Bilinear sample in linear light; false outside a contained / covering pattern.
  auto sample = [&](Vec2d t, std::array<float, 4>& v) {
    if (tile) {
      t = {t.x - std::floor(t.x), t.y - std::floor(t.y)};
    } else if (t.x < 0 || t.x > 1 || t.y < 0 || t.y > 1) {
      return false;
    }
    const double x = t.x * pw - 0.5, y = (1 - t.y) * ph - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const float ax = float(x - fx), ay = float(y - fy);
    auto at = [&](int xi, int yi) -> const std::array<float, 4>& {
      xi = tile ? ((xi % pw) + pw) % pw : std::clamp(xi, 0, pw - 1);
      yi = tile ? ((yi % ph) + ph) % ph : std::clamp(yi, 0, ph - 1);
      return pat[size_t(yi) * pw + xi];
    };
    const int x0 = int(fx), y0 = int(fy);
    const auto &a = at(x0, y0), &b = at(x0 + 1, y0), &c = at(x0, y0 + 1), &d = at(x0 + 1, y0 + 1);
    for (int k = 0; k < 4; ++k)
      v[k] = (a[k] * (1 - ax) + b[k] * ax) * (1 - ay) + (c[k] * (1 - ax) + d[k] * ax) * ay;
    return true;
  };

  // Texel ownership: the segment's faces as chart 1, all others as chart 0.
  Mesh owner_mesh;
  owner_mesh.positions = mesh.positions;
  owner_mesh.triangles = mesh.triangles;
  owner_mesh.uv = mesh.uv;
  owner_mesh.face_chart.resize(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) owner_mesh.face_chart[f] = mesh.face_segment[f] == int32_t(segment) ? 1 : 0;
  const std::vector<int32_t> owner = texel_chart_map(owner_mesh, W, H);
  owner_mesh = Mesh{};

  std::vector<int32_t> slot(mesh.triangles.size(), -1);
  for (size_t i = 0; i < fl.faces.size(); ++i) slot[fl.faces[i]] = int32_t(i);

  float lut[256];
  for (int k = 0; k < 256; ++k) lut[k] = srgb_to_linear(float(k) / 255.f);
  const bool srgb = texture.color_space == ColorSpace::srgb;
  const bool u8 = texture.type == PixelType::u8;
  const int nc = texture.channels;
  res.texture = texture;
  Image& out = res.texture;
  std::atomic<uint64_t> painted{0};

  for_each_texel_tile(mesh, W, H, o.grid, [&](const TexelTile& t) {
    uint64_t local = 0;
    for (size_t i = 0; i < t.texel.size(); ++i) {
      const uint32_t idx = t.texel[i];
      if (owner[idx] != 1) continue;
      float acc[4] = {0, 0, 0, 0};
      uint32_t n = 0;
      for (uint32_t s = t.start[i]; s < t.start[i + 1]; ++s) {
        const TexelSample& ts = t.samples[s];
        const int32_t k = slot[ts.face];
        if (k < 0) continue;
        ++n;
        const auto& q = fl.flat[size_t(k)];
        const double w0 = 1.0 - ts.w1 - ts.w2;
        const Vec2d p = q[0] * w0 + q[1] * double(ts.w1) + q[2] * double(ts.w2);
        std::array<float, 4> v;
        if (!sample(pattern_coord(p), v)) continue;
        for (int c = 0; c < 3; ++c) acc[c] += v[c] * v[3];
        acc[3] += v[3];
      }
      if (n == 0 || acc[3] <= 0) continue;
      const float alpha = acc[3] / float(n);
      const int x = int(idx % uint32_t(W)), y = int(idx / uint32_t(W));
      for (int c = 0; c < 3; ++c) {
        const float pc = acc[c] / acc[3];
        const size_t j = size_t(x) * nc + c;
        float b = u8 ? texture.row<uint8_t>(y)[j] / 255.f : texture.row<uint16_t>(y)[j] / 65535.f;
        if (srgb) b = u8 ? lut[texture.row<uint8_t>(y)[j]] : srgb_to_linear(b);
        float mixed = pc;
        if (o.mode == PaintMode::multiply) mixed = b * pc;
        else if (o.mode == PaintMode::overlay) mixed = overlay(b, pc);
        float v = std::clamp(b + (mixed - b) * alpha, 0.f, 1.f);
        if (srgb) v = linear_to_srgb(v);
        if (u8) out.row<uint8_t>(y)[j] = uint8_t(std::lround(v * 255.f));
        else out.row<uint16_t>(y)[j] = uint16_t(std::lround(v * 65535.f));
      }
      ++local;
    }
    painted += local;
  });
  r.painted_texels = painted.load();

  // Gutters: texels under no chart whose nearest covered texel is the segment's take its value.
  std::vector<uint8_t> mask(owner.size());
  for (size_t i = 0; i < owner.size(); ++i) {
    mask[i] = owner[i] >= 0;
    r.segment_texels += owner[i] == 1;
  }
  if (o.gutter > 0) {
    const std::vector<int32_t> src = gutter_sources(mask, W, H, o.gutter);
    const size_t px = size_t(nc) * bytes_per_channel(out.type);
    for (size_t i = 0; i < owner.size(); ++i) {
      if (owner[i] >= 0 || src[i] < 0 || owner[size_t(src[i])] != 1) continue;
      std::copy_n(out.data.data() + size_t(src[i]) * px, px, out.data.data() + i * px);
      ++r.gutter_texels;
    }
  }
  {
    const size_t px = size_t(nc) * bytes_per_channel(out.type);
    for (size_t i = 0; i < owner.size(); ++i)
      r.changed_texels += !std::equal(out.data.begin() + i * px, out.data.begin() + (i + 1) * px, texture.data.begin() + i * px);
  }

  // The pattern map's Jacobian per face: surface (orthonormal face frame) -> pattern pixels.
  std::vector<std::pair<double, double>> aspects, sizes;
  double wsum = 0, smean = 0, orient = 0, owsum = 0;
  for (size_t i = 0; i < fl.faces.size(); ++i) {
    const FaceGeom g = face_geom(mesh, fl.faces[i]);
    Vec2d t[3];
    for (int c = 0; c < 3; ++c) {
      const Vec2d pc = pattern_coord(fl.flat[i][c]);
      t[c] = {pc.x * pw, pc.y * ph};
    }
    const FaceJacobian fj = face_jacobian(g, t);
    const double s1 = fj.s1, s2 = fj.s2;
    if (!(s2 > 0)) continue;
    const double size = std::sqrt(s1 * s2);
    aspects.push_back({s1 / s2, g.area});
    sizes.push_back({size, g.area});
    r.pattern.aspect_max = std::max(r.pattern.aspect_max, s1 / s2);
    wsum += g.area;
    smean += size * g.area;
    // The surface direction the pattern's up comes from: J^-1 (0, 1), in the face frame.
    const Vec3d pup = fj.up;
    const Vec3d n = normalized(cross(g.e1, g.e2));
    Vec3d wup = kUp - n * dot(kUp, n);
    if (length(wup) < 0.2) continue;  // a near-horizontal face has no world up to compare with
    const double ang = std::atan2(dot(cross(normalized(wup), normalized(pup)), n), dot(normalized(wup), normalized(pup)));
    orient += ang * ang * g.area;
    owsum += g.area;
  }
  if (wsum > 0) {
    smean /= wsum;
    double var = 0, am = 0;
    for (size_t k = 0; k < sizes.size(); ++k) {
      var += (sizes[k].first - smean) * (sizes[k].first - smean) * sizes[k].second;
      am += aspects[k].first * aspects[k].second;
    }
    r.pattern.aspect_mean = am / wsum;
    r.pattern.size_cv = std::sqrt(var / wsum) / smean;
    r.pattern.aspect_p95 = weighted_percentile(aspects, 0.95);
    const double p5 = weighted_percentile(sizes, 0.05), p95 = weighted_percentile(sizes, 0.95);
    r.pattern.size_p95_over_p5 = p5 > 0 ? p95 / p5 : 0;
  }
  // Pattern jumps at the seams between the segment's UV charts: per mesh vertex used by several
  // charts, the spread of its pattern points (in tiles), averaged over such vertices.
  {
    std::unordered_map<uint32_t, std::vector<std::pair<uint32_t, Vec2d>>> at;
    for (size_t i = 0; i < fl.faces.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        const uint32_t uvi = mesh.uv.index[fl.faces[i]][c];
        auto& list = at[mesh.triangles[fl.faces[i]][c]];
        bool seen = false;
        for (auto& [u, p] : list) seen = seen || u == uvi;
        if (!seen) list.push_back({uvi, pattern_coord(fl.flat[i][c])});
      }
    double sum = 0;
    uint64_t n = 0;
    for (auto& [v, list] : at) {
      if (list.size() < 2) continue;
      double worst = 0;
      for (size_t a = 0; a < list.size(); ++a)
        for (size_t b = a + 1; b < list.size(); ++b)
          worst = std::max(worst, std::hypot(list[a].second.x - list[b].second.x, list[a].second.y - list[b].second.y));
      sum += worst;
      ++n;
    }
    r.pattern.seam_vertices = n;
    r.pattern.seam_jump_tiles = n ? sum / double(n) : 0;
  }
  if (owsum > 0) r.pattern.orientation_rms_deg = std::sqrt(orient / owsum) * 180 / std::numbers::pi;
  return res;
}

}  // namespace texforge
