// The rasterizer behind render.hpp. Three steps, each a plain loop over flat arrays:
//  1. setup   (parallel over triangle chunks): camera-space vertices, near-plane and guard-band
//             clipping, snapping to 1/256 pixel -> ScreenTri list in source-triangle order;
//  2. binning (serial, cheap): each ScreenTri's index into the 32x32-pixel tiles its bounds touch;
//  3. tiles   (parallel): per tile, every binned triangle in order into a sample buffer (exact
//             integer edge tests, top-left rule, 1/z depth), then shading and resolve per pixel.
// A tile's pixels depend only on the triangles binned to it, in their order: the output does not
// depend on scheduling or thread count.
#include "render/render.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "core/tangents.hpp"

namespace texforge {

namespace {

constexpr int kSubpixelBits = 8;
constexpr int64_t kSubpixel = 1 << kSubpixelBits;  // fixed-point units per pixel
constexpr int kTile = 32;                          // tile side in pixels
constexpr uint32_t kNoFace = std::numeric_limits<uint32_t>::max();

// Sample offsets inside a pixel, in 1/256 pixel.
struct SamplePattern {
  int count;
  std::array<int32_t, 16> x, y;
};
SamplePattern sample_pattern(int samples) {
  SamplePattern p{samples, {}, {}};
  if (samples == 1) {
    p.x[0] = p.y[0] = 128;
  } else if (samples == 4) {  // rotated grid (the D3D 4x pattern), offsets in 1/16 pixel
    const int ox[4] = {-2, 6, -6, 2}, oy[4] = {-6, -2, 2, 6};
    for (int i = 0; i < 4; ++i) p.x[size_t(i)] = 128 + 16 * ox[i], p.y[size_t(i)] = 128 + 16 * oy[i];
  } else if (samples == 16) {  // 4x4 grid at (i + 0.5) / 4
    for (int i = 0; i < 16; ++i) p.x[size_t(i)] = 32 + 64 * (i % 4), p.y[size_t(i)] = 32 + 64 * (i / 4);
  } else {
    throw Error("render: samples must be 1, 4 or 16 (got " + std::to_string(samples) + ")");
  }
  return p;
}

// A vertex of a clipped polygon: camera-space position and barycentrics on its source triangle.
struct ClipVertex {
  Vec3d p;
  Vec3d b;
};

// A triangle ready to rasterize: fixed-point screen vertices with positive signed area.
struct ScreenTri {
  std::array<int64_t, 3> x, y;  // 1/256 pixel: coverage (exact integer edge tests)
  std::array<double, 3> u, v;   // pixels, unsnapped: interpolation
  std::array<double, 3> inv_z;  // 1 / camera depth per vertex
  std::array<Vec3f, 3> bary;    // barycentrics of each vertex on the source face
  uint32_t face;
  bool identity;                // bary is the identity (unclipped, unpermuted)
  int32_t px0, py0, px1, py1;   // pixel bounds (inclusive), clamped to the image
};

// A clip plane a*x + b*y + c*z + d >= 0 in camera space.
struct Plane {
  double a, b, c, d;
  double at(Vec3d p) const { return a * p.x + b * p.y + c * p.z + d; }
};

// Sutherland-Hodgman against one plane. The intersection is always computed from the inside
// vertex towards the outside one, so two triangles sharing an edge get bit-identical points.
int clip_polygon(const ClipVertex* in, int n, const Plane& pl, ClipVertex* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % n];
    const double da = pl.at(a.p), db = pl.at(b.p);
    if (da >= 0) out[m++] = a;
    if ((da >= 0) != (db >= 0)) {
      const ClipVertex& s = da >= 0 ? a : b;  // inside
      const ClipVertex& o = da >= 0 ? b : a;  // outside
      const double ds = da >= 0 ? da : db, dout = da >= 0 ? db : da;
      const double t = ds / (ds - dout);
      out[m++] = {s.p + (o.p - s.p) * t, s.b + (o.b - s.b) * t};
    }
  }
  return m;
}

int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

struct Setup {
  const Camera& cam;
  double near;
  double guard;  // pixels beyond the image edges that screen coordinates may reach
  bool cull;
  int width, height;

  Plane planes[5];

  Setup(const Camera& c, double near_z, bool cull_back)
      : cam(c), near(near_z), cull(cull_back), width(c.width), height(c.height) {
    guard = 64.0 + std::max(width, height);
    const double W = width, H = height;
    planes[0] = {0, 0, 1, -near};                        // z >= near
    planes[1] = {cam.fx, 0, cam.cx + guard, 0};          // u >= -guard
    planes[2] = {-cam.fx, 0, W + guard - cam.cx, 0};     // u <= W + guard
    planes[3] = {0, cam.fy, cam.cy + guard, 0};          // v >= -guard
    planes[4] = {0, -cam.fy, H + guard - cam.cy, 0};     // v <= H + guard
  }

  bool inside_all(Vec3d p) const {
    for (const Plane& pl : planes)
      if (pl.at(p) < 0) return false;
    return true;
  }

  // Emits the screen triangles of source face `f` with camera-space corners `p`.
  // Returns whether the face needed clipping.
  template <typename Emit>
  bool add(uint32_t f, const std::array<Vec3d, 3>& p, Emit&& emit) const {
    for (const Plane& pl : planes)  // trivially outside one plane: nothing to draw
      if (pl.at(p[0]) < 0 && pl.at(p[1]) < 0 && pl.at(p[2]) < 0) return false;
    if (inside_all(p[0]) && inside_all(p[1]) && inside_all(p[2])) {
      const ClipVertex v[3] = {{p[0], {1, 0, 0}}, {p[1], {0, 1, 0}}, {p[2], {0, 0, 1}}};
      emit_polygon(f, v, 3, true, emit);
      return false;
    }
    ClipVertex a[16], b[16];
    a[0] = {p[0], {1, 0, 0}}, a[1] = {p[1], {0, 1, 0}}, a[2] = {p[2], {0, 0, 1}};
    int n = 3;
    for (const Plane& pl : planes) {
      n = clip_polygon(a, n, pl, b);
      std::copy(b, b + n, a);
      if (n < 3) return true;
    }
    emit_polygon(f, a, n, false, emit);
    return true;
  }

  template <typename Emit>
  void emit_polygon(uint32_t f, const ClipVertex* v, int n, bool identity, Emit&& emit) const {
    // Project and snap every vertex once, then fan-triangulate.
    int64_t X[16], Y[16];
    double U[16], V[16], iz[16];
    for (int i = 0; i < n; ++i) {
      iz[i] = 1.0 / v[i].p.z;
      U[i] = cam.fx * v[i].p.x * iz[i] + cam.cx, V[i] = cam.fy * v[i].p.y * iz[i] + cam.cy;
      X[i] = std::llround(U[i] * double(kSubpixel));
      Y[i] = std::llround(V[i] * double(kSubpixel));
    }
    for (int k = 1; k + 1 < n; ++k) {
      int idx[3] = {0, k, k + 1};
      const int64_t area = (X[idx[1]] - X[idx[0]]) * (Y[idx[2]] - Y[idx[0]]) - (Y[idx[1]] - Y[idx[0]]) * (X[idx[2]] - X[idx[0]]);
      if (area == 0) continue;
      // With y down, a triangle that is counter-clockwise seen from outside has negative area.
      const bool back = area > 0;
      if (cull && back) continue;
      if (area < 0) std::swap(idx[1], idx[2]);
      ScreenTri t;
      int64_t minx = X[idx[0]], maxx = minx, miny = Y[idx[0]], maxy = miny;
      for (int c = 0; c < 3; ++c) {
        const int i = idx[c];
        t.x[size_t(c)] = X[i], t.y[size_t(c)] = Y[i];
        t.u[size_t(c)] = U[i], t.v[size_t(c)] = V[i];
        t.inv_z[size_t(c)] = iz[i];
        t.bary[size_t(c)] = {float(v[i].b.x), float(v[i].b.y), float(v[i].b.z)};
        minx = std::min(minx, X[i]), maxx = std::max(maxx, X[i]);
        miny = std::min(miny, Y[i]), maxy = std::max(maxy, Y[i]);
      }
      t.face = f;
      t.identity = identity && idx[1] == 1;
      t.px0 = int32_t(std::max<int64_t>(0, floor_div(minx, kSubpixel)));
      t.py0 = int32_t(std::max<int64_t>(0, floor_div(miny, kSubpixel)));
      t.px1 = int32_t(std::min<int64_t>(width - 1, floor_div(maxx, kSubpixel)));
      t.py1 = int32_t(std::min<int64_t>(height - 1, floor_div(maxy, kSubpixel)));
      if (t.px0 > t.px1 || t.py0 > t.py1) continue;
      emit(t, back);
    }
  }
};

// Calls hit(k, l0, l1, l2) for every sample of the tile (pixel origin tx, ty; size tw x th) that
// `t` covers, with k the sample's index in the tile and l the screen-space barycentrics.
template <typename Hit>
void rasterize(const ScreenTri& t, const SamplePattern& sp, int tx, int ty, int tw, int th, Hit&& hit) {
  const int x0 = std::max(t.px0, tx), x1 = std::min(t.px1, tx + tw - 1);
  const int y0 = std::max(t.py0, ty), y1 = std::min(t.py1, ty + th - 1);
  if (x0 > x1 || y0 > y1) return;
  // Edge i is opposite vertex i: from v[i+1] to v[i+2]. E_i(p) = A*X + B*Y + C, > 0 inside.
  int64_t A[3], B[3], C[3], bias[3];
  for (int i = 0; i < 3; ++i) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    const int64_t dx = t.x[size_t(b)] - t.x[size_t(a)], dy = t.y[size_t(b)] - t.y[size_t(a)];
    A[i] = -dy, B[i] = dx, C[i] = dy * t.x[size_t(a)] - dx * t.y[size_t(a)];
    // Top-left rule (y down, positive area): a sample exactly on a top edge (horizontal, going
    // right) or a left edge (going up) is inside; on any other edge it is outside.
    const bool top_left = dy < 0 || (dy == 0 && dx > 0);
    bias[i] = top_left ? 0 : 1;
  }
  // Barycentrics as planes l_i = a*x + b*y + c over pixel coordinates, from the unsnapped
  // vertices (snapping decides coverage only); from the snapped ones for a sliver whose unsnapped
  // orientation differs.
  double la[3], lb[3], lc[3];
  const double area = (t.u[1] - t.u[0]) * (t.v[2] - t.v[0]) - (t.v[1] - t.v[0]) * (t.u[2] - t.u[0]);
  const double area_fixed = double(A[0] * t.x[0] + B[0] * t.y[0] + C[0]);  // in (1/256 px)^2
  const bool exact = area > 1e-3 * area_fixed / double(kSubpixel * kSubpixel);
  for (int i = 0; i < 3; ++i) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    if (exact) {
      const double dx = t.u[size_t(b)] - t.u[size_t(a)], dy = t.v[size_t(b)] - t.v[size_t(a)];
      la[i] = -dy / area, lb[i] = dx / area, lc[i] = (dy * t.u[size_t(a)] - dx * t.v[size_t(a)]) / area;
    } else {
      // E_i(X, Y) / area_fixed with X = x * 256, Y = y * 256.
      la[i] = double(A[i]) * double(kSubpixel) / area_fixed, lb[i] = double(B[i]) * double(kSubpixel) / area_fixed;
      lc[i] = double(C[i]) / area_fixed;
    }
  }
  const int n = sp.count;
  for (int py = y0; py <= y1; ++py) {
    for (int px = x0; px <= x1; ++px) {
      const size_t base = (size_t(py - ty) * size_t(tw) + size_t(px - tx)) * size_t(n);
      for (int k = 0; k < n; ++k) {
        const int64_t X = int64_t(px) * kSubpixel + sp.x[size_t(k)];
        const int64_t Y = int64_t(py) * kSubpixel + sp.y[size_t(k)];
        const int64_t e0 = A[0] * X + B[0] * Y + C[0];
        if (e0 < bias[0]) continue;
        const int64_t e1 = A[1] * X + B[1] * Y + C[1];
        if (e1 < bias[1]) continue;
        const int64_t e2 = A[2] * X + B[2] * Y + C[2];
        if (e2 < bias[2]) continue;
        const double fx = double(X) / double(kSubpixel), fy = double(Y) / double(kSubpixel);
        hit(base + size_t(k), la[0] * fx + lb[0] * fy + lc[0], la[1] * fx + lb[1] * fy + lc[1], la[2] * fx + lb[2] * fy + lc[2]);
      }
    }
  }
}

// What a sample sees: the nearest face and its (perspective-correct) barycentrics b1, b2.
struct Sample {
  float inv_z;
  uint32_t face;
  float b1, b2;
};

// Depth-tested drawing of `t` into a tile's samples: 1/z is linear in screen space; the
// perspective-correct weights are l_i / z_i normalized; ties keep the earlier triangle.
void draw(const ScreenTri& t, const SamplePattern& sp, int tx, int ty, int tw, int th, Sample* samples) {
  rasterize(t, sp, tx, ty, tw, th, [&](size_t k, double l0, double l1, double l2) {
    const double w0 = l0 * t.inv_z[0], w1 = l1 * t.inv_z[1], w2 = l2 * t.inv_z[2];
    const double iz = w0 + w1 + w2;
    const float fiz = float(iz);
    if (!(fiz > samples[k].inv_z)) return;
    const double r = 1.0 / iz;
    double b1, b2;
    if (t.identity) {
      b1 = w1 * r, b2 = w2 * r;
    } else {
      const double q0 = w0 * r, q1 = w1 * r, q2 = w2 * r;
      b1 = q0 * t.bary[0].y + q1 * t.bary[1].y + q2 * t.bary[2].y;
      b2 = q0 * t.bary[0].z + q1 * t.bary[1].z + q2 * t.bary[2].z;
    }
    samples[k] = {fiz, t.face, float(b1), float(b2)};
  });
}

// Screen triangles of a mesh seen by a camera, binned into tiles.
struct Raster {
  int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
  std::vector<ScreenTri> tris;
  std::vector<std::vector<uint32_t>> bins;  // per tile, indices into tris in order
  std::vector<uint8_t> back_face;           // per source face: seen from behind
  uint64_t clipped = 0;                     // source faces that needed clipping

  size_t tile_count() const { return bins.size(); }
  // Origin and size of tile i.
  void tile(size_t i, int& tx, int& ty, int& tw, int& th) const {
    tx = int(i % size_t(tiles_x)) * kTile, ty = int(i / size_t(tiles_x)) * kTile;
    tw = std::min(kTile, width - tx), th = std::min(kTile, height - ty);
  }
};

void check_camera(const Camera& cam) {
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 32768 || cam.height > 32768)
    throw Error("render: camera image size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                " is not in 1..32768");
  for (double v : {cam.fx, cam.fy, cam.cx, cam.cy})
    if (!std::isfinite(v)) throw Error("render: camera intrinsics are not finite");
  if (cam.fx == 0 || cam.fy == 0) throw Error("render: camera focal length is zero");
  for (double v : cam.R)
    if (!std::isfinite(v)) throw Error("render: camera rotation is not finite");
  if (!std::isfinite(cam.t.x) || !std::isfinite(cam.t.y) || !std::isfinite(cam.t.z))
    throw Error("render: camera translation is not finite");
}

// Steps 1 and 2: setup (in fixed chunks, so the list is in face order whatever the threads) and
// binning.
Raster prepare(const Mesh& mesh, const Camera& cam, const RenderOptions& o) {
  validate(mesh, "render");
  check_camera(cam);
  Raster r;
  r.width = cam.width, r.height = cam.height;
  const size_t nf = mesh.triangles.size();
  std::vector<Vec3d> pc(mesh.positions.size());
  tbb::parallel_for(size_t(0), pc.size(), [&](size_t i) { pc[i] = world_to_camera(cam, to_double(mesh.positions[i])); });
  double near = o.near;
  if (!(near > 0)) {
    double zmax = 0;
    for (const Vec3d& p : pc) zmax = std::max(zmax, p.z);
    near = zmax > 0 ? 1e-5 * zmax : 1e-9;
  }
  const Setup setup(cam, near, o.cull_backfaces);
  constexpr size_t kChunk = 4096;
  const size_t chunks = (nf + kChunk - 1) / kChunk;
  std::vector<std::vector<ScreenTri>> parts(chunks);
  std::vector<uint32_t> clipped(chunks, 0);
  r.back_face.assign(nf, 0);
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
    std::vector<ScreenTri>& out = parts[c];
    for (size_t f = c * kChunk; f < std::min(nf, (c + 1) * kChunk); ++f) {
      const Tri& tri = mesh.triangles[f];
      const std::array<Vec3d, 3> p = {pc[tri[0]], pc[tri[1]], pc[tri[2]]};
      clipped[c] += setup.add(uint32_t(f), p, [&](const ScreenTri& t, bool back) {
        out.push_back(t);
        r.back_face[f] = back;
      });
    }
  });
  for (auto& p : parts) r.tris.insert(r.tris.end(), p.begin(), p.end());
  for (uint32_t c : clipped) r.clipped += c;

  r.tiles_x = (r.width + kTile - 1) / kTile, r.tiles_y = (r.height + kTile - 1) / kTile;
  r.bins.resize(size_t(r.tiles_x) * size_t(r.tiles_y));
  for (uint32_t i = 0; i < r.tris.size(); ++i) {
    const ScreenTri& t = r.tris[i];
    for (int ty = t.py0 / kTile; ty <= t.py1 / kTile; ++ty)
      for (int tx = t.px0 / kTile; tx <= t.px1 / kTile; ++tx) r.bins[size_t(ty) * size_t(r.tiles_x) + size_t(tx)].push_back(i);
  }
  return r;
}

// Step 3a: the depth-tested samples of tile i.
void draw_tile(const Raster& r, const SamplePattern& sp, size_t i, std::vector<Sample>& samples) {
  int tx, ty, tw, th;
  r.tile(i, tx, ty, tw, th);
  samples.assign(size_t(tw) * size_t(th) * size_t(sp.count), Sample{0.f, kNoFace, 0.f, 0.f});
  for (uint32_t t : r.bins[i]) draw(r.tris[t], sp, tx, ty, tw, th, samples.data());
}

// A texture converted once to linear RGBA float for bilinear lookups.
struct LinearTexture {
  int width = 0, height = 0;
  std::vector<Vec4f> texels;
};

LinearTexture linearize(const Image& img) {
  LinearTexture t;
  if (img.empty()) return t;
  t.width = img.width, t.height = img.height;
  t.texels.resize(size_t(img.width) * size_t(img.height));
  float lut8[256];
  for (int i = 0; i < 256; ++i) lut8[i] = srgb_to_linear(float(i) / 255.f);
  const bool srgb = img.color_space == ColorSpace::srgb;
  const int ch = img.channels;
  tbb::parallel_for(0, img.height, [&](int y) {
    for (int x = 0; x < img.width; ++x) {
      float v[4] = {0, 0, 0, 1};
      const size_t i = size_t(x) * size_t(ch);
      for (int c = 0; c < ch; ++c) {
        float f;
        if (img.type == PixelType::u8) {
          const uint8_t b = img.row<uint8_t>(y)[i + size_t(c)];
          f = (srgb && !(c == 1 && ch == 2) && c != 3) ? lut8[b] : float(b) / 255.f;
        } else {
          f = img.type == PixelType::u16 ? float(img.row<uint16_t>(y)[i + size_t(c)]) / 65535.f
                                         : img.row<float>(y)[i + size_t(c)];
          if (srgb && !(c == 1 && ch == 2) && c != 3) f = srgb_to_linear(std::clamp(f, 0.f, 1.f));
        }
        v[c] = f;
      }
      if (ch <= 2) v[3] = ch == 2 ? v[1] : 1.f, v[1] = v[2] = v[0];
      t.texels[size_t(y) * size_t(img.width) + size_t(x)] = {v[0], v[1], v[2], v[3]};
    }
  });
  return t;
}

// Bilinear, repeat wrapping, OBJ-style v (row 0 = v 1); texel centres at (i + 0.5) / W.
Vec3f sample_bilinear(const LinearTexture& t, float u, float v) {
  if (!std::isfinite(u) || !std::isfinite(v)) u = v = 0;
  const float x = u * float(t.width) - 0.5f, y = (1.f - v) * float(t.height) - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = x - fx0, ay = y - fy0;
  auto wrap = [](int64_t i, int n) { return int((i % n + n) % n); };
  const int x0 = wrap(int64_t(fx0), t.width), x1 = wrap(int64_t(fx0) + 1, t.width);
  const int y0 = wrap(int64_t(fy0), t.height), y1 = wrap(int64_t(fy0) + 1, t.height);
  const Vec4f& a = t.texels[size_t(y0) * size_t(t.width) + size_t(x0)];
  const Vec4f& b = t.texels[size_t(y0) * size_t(t.width) + size_t(x1)];
  const Vec4f& c = t.texels[size_t(y1) * size_t(t.width) + size_t(x0)];
  const Vec4f& d = t.texels[size_t(y1) * size_t(t.width) + size_t(x1)];
  auto mix = [&](int k) {
    const float top = a[k] + (b[k] - a[k]) * ax, bot = c[k] + (d[k] - c[k]) * ax;
    return top + (bot - top) * ay;
  };
  return {mix(0), mix(1), mix(2)};
}

// Linear value -> 8-bit sRGB code, rounded exactly as round(linear_to_srgb(v) * 255): the code is
// the number of code boundaries (midpoints between codes, in linear) below v.
struct SrgbEncoder {
  float bounds[255];
  SrgbEncoder() {
    for (int k = 0; k < 255; ++k) bounds[k] = srgb_to_linear((float(k) + 0.5f) / 255.f);
  }
  uint8_t operator()(float v) const {
    return uint8_t(std::upper_bound(bounds, bounds + 255, v) - bounds);
  }
};

// How each face is coloured in textured mode.
enum class FaceColor : uint8_t { texture, vertex, lit };

}  // namespace

namespace {

// An orbit camera at distance 1 (placeholder) plus what fitting needs.
struct OrbitPose {
  Vec3d centre, dir, right, down, forward;  // dir: centre -> camera
};

OrbitPose orbit_pose(const Bounds& b, double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * M_PI / 180.0;
  const double el = std::clamp(elevation_deg, -89.9, 89.9) * M_PI / 180.0;
  OrbitPose p;
  p.centre = {0, 0, 0};
  if (b.min.x <= b.max.x)
    p.centre = {0.5 * (double(b.min.x) + b.max.x), 0.5 * (double(b.min.y) + b.max.y), 0.5 * (double(b.min.z) + b.max.z)};
  p.dir = {std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  p.forward = p.dir * -1.0;
  p.right = normalized(cross(p.forward, Vec3d{0, 1, 0}));
  p.down = cross(p.forward, p.right);
  return p;
}

Camera orbit_intrinsics(int width, int height, double fov_deg) {
  if (width <= 0 || height <= 0) throw Error("render: image size must be positive");
  if (!(fov_deg > 0 && fov_deg < 180)) throw Error("render: field of view must be in (0, 180) degrees");
  Camera c;
  c.width = width, c.height = height;
  c.fy = 0.5 * height / std::tan(0.5 * fov_deg * M_PI / 180.0);
  c.fx = c.fy;
  c.cx = 0.5 * width, c.cy = 0.5 * height;
  return c;
}

// The smallest distance D at which every bounds corner q (relative to the centre) projects inside
// the image: |q.right| / (D + q.forward) <= (W/2) / fx, same for down; at least just in front.
double fitting_distance(const Bounds& b, const OrbitPose& p, const Camera& k) {
  const double tx = 0.5 * k.width / k.fx, ty = 0.5 * k.height / k.fy;
  double d = 0;
  bool any = false;
  for (int i = 0; i < 8 && b.min.x <= b.max.x; ++i) {
    const Vec3d q = Vec3d{i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y, i & 4 ? b.max.z : b.min.z} - p.centre;
    const double x = dot(p.right, q), y = dot(p.down, q), z = dot(p.forward, q);
    d = std::max({d, std::abs(x) / tx - z, std::abs(y) / ty - z, 1e-6 - z});
    any = true;
  }
  return any && d > 0 && std::isfinite(d) ? d : 1.0;
}

Camera place(const OrbitPose& p, Camera c, double distance) {
  const Vec3d eye = p.centre + p.dir * distance;
  c.R = {p.right.x, p.right.y, p.right.z, p.down.x, p.down.y, p.down.z, p.forward.x, p.forward.y, p.forward.z};
  c.t = {-dot(p.right, eye), -dot(p.down, eye), -dot(p.forward, eye)};
  return c;
}

void check_factor(double f) {
  if (!(f > 0) || !std::isfinite(f)) throw Error("render: distance factor must be positive");
}

}  // namespace

Camera orbit_camera(const Bounds& b, double azimuth_deg, double elevation_deg, double distance_factor, int width,
                    int height, double fov_deg) {
  check_factor(distance_factor);
  const Camera k = orbit_intrinsics(width, height, fov_deg);
  const OrbitPose p = orbit_pose(b, azimuth_deg, elevation_deg);
  return place(p, k, distance_factor * fitting_distance(b, p, k));
}

std::vector<Camera> turntable_cameras(const Bounds& b, int count, double elevation_deg, double distance_factor,
                                      int width, int height, double fov_deg) {
  if (count <= 0) throw Error("render: a turntable needs at least one view");
  check_factor(distance_factor);
  const Camera k = orbit_intrinsics(width, height, fov_deg);
  std::vector<OrbitPose> poses;
  double d = 0;
  for (int i = 0; i < count; ++i) {
    poses.push_back(orbit_pose(b, 360.0 * i / count, elevation_deg));
    d = std::max(d, fitting_distance(b, poses.back(), k));
  }
  std::vector<Camera> out;
  for (const OrbitPose& p : poses) out.push_back(place(p, k, distance_factor * d));
  return out;
}

Image render(const Mesh& mesh, const Camera& cam, const std::vector<Image>& textures, const RenderOptions& o,
             RenderReport* report) {
  const auto start = std::chrono::steady_clock::now();
  const SamplePattern sp = sample_pattern(o.samples);
  const Raster raster = prepare(mesh, cam, o);
  const std::vector<uint8_t>& back_face = raster.back_face;
  const int W = cam.width, H = cam.height;
  const size_t nf = mesh.triangles.size();

  // Shading inputs.
  const Shading mode = o.shading;
  // Per face: material factor (linear), texture (index into lin_tex or -1), colour source.
  std::vector<LinearTexture> lin_tex(textures.size());
  std::vector<uint8_t> tex_used(textures.size(), 0);
  std::vector<int32_t> face_tex(nf, -1);
  std::vector<FaceColor> face_color(nf, FaceColor::lit);
  std::vector<Vec3f> face_factor(nf, Vec3f{1, 1, 1});
  bool any_textured = false;
  for (size_t f = 0; f < nf; ++f) {
    int32_t mat = -1;
    if (!mesh.face_segment.empty()) {
      const int32_t s = mesh.face_segment[f];
      if (s >= 0 && size_t(s) < mesh.segments.size()) mat = mesh.segments[size_t(s)].material;
    } else if (mesh.materials.size() == 1) {
      mat = 0;
    }
    if (mat >= 0 && size_t(mat) < mesh.materials.size()) {
      const Material& m = mesh.materials[size_t(mat)];
      face_factor[f] = {m.base_color.x, m.base_color.y, m.base_color.z};
      const int32_t ti = m.base_color_texture;
      if (ti >= 0 && size_t(ti) < textures.size() && !textures[size_t(ti)].empty() && !mesh.uv.empty()) {
        face_tex[f] = ti;
        tex_used[size_t(ti)] = 1;
      }
    }
    if (mode == Shading::textured) {
      face_color[f] = face_tex[f] >= 0 ? FaceColor::texture : !mesh.colors.empty() ? FaceColor::vertex : FaceColor::lit;
      any_textured |= face_color[f] != FaceColor::lit;
    }
  }
  const bool need_normals = mode == Shading::shaded || mode == Shading::normals ||
                            (mode == Shading::textured && std::find(face_color.begin(), face_color.end(), FaceColor::lit) != face_color.end());
  CornerAttribute<Vec3f> computed_normals;
  const CornerAttribute<Vec3f>* normals = &mesh.normal;
  if (need_normals && mesh.normal.empty() && nf > 0) {
    Mesh tmp;
    tmp.positions = mesh.positions;
    tmp.triangles = mesh.triangles;
    compute_normals(tmp);
    computed_normals = std::move(tmp.normal);
    normals = &computed_normals;
  }
  if (mode == Shading::textured)
    for (size_t i = 0; i < textures.size(); ++i)
      if (tex_used[i]) lin_tex[i] = linearize(textures[i]);
  std::vector<Vec3f> vertex_lin;
  if (mode == Shading::textured && !mesh.colors.empty()) {
    vertex_lin.resize(mesh.colors.size());
    for (size_t i = 0; i < mesh.colors.size(); ++i)
      vertex_lin[i] = {srgb_to_linear(std::clamp(mesh.colors[i].x, 0.f, 1.f)),
                       srgb_to_linear(std::clamp(mesh.colors[i].y, 0.f, 1.f)),
                       srgb_to_linear(std::clamp(mesh.colors[i].z, 0.f, 1.f))};
  }
  // Light direction (world, surface -> light).
  Vec3d light = normalized(to_double(o.light_direction));
  if (o.headlight) {
    const Vec3d right{cam.R[0], cam.R[1], cam.R[2]}, down{cam.R[3], cam.R[4], cam.R[5]}, fwd{cam.R[6], cam.R[7], cam.R[8]};
    light = normalized(fwd * -1.0 + down * -0.4 + right * -0.3);
  }
  const Vec3f L{float(light.x), float(light.y), float(light.z)};
  const float ambient = std::clamp(o.ambient, 0.f, 1.f);
  const Vec3f bg_lin{srgb_to_linear(std::clamp(o.background.x, 0.f, 1.f)),
                     srgb_to_linear(std::clamp(o.background.y, 0.f, 1.f)),
                     srgb_to_linear(std::clamp(o.background.z, 0.f, 1.f))};
  const SrgbEncoder encode;

  auto shade = [&](const Sample& s) -> Vec3f {
    const size_t f = s.face;
    const float b1 = s.b1, b2 = s.b2, b0 = 1.f - b1 - b2;
    if (mode == Shading::mask) return {1, 1, 1};
    if (mode == Shading::textured && face_color[f] == FaceColor::texture) {
      const Vec2f a = mesh.uv.at(f, 0), b = mesh.uv.at(f, 1), c = mesh.uv.at(f, 2);
      const Vec3f t = sample_bilinear(lin_tex[size_t(face_tex[f])], b0 * a.x + b1 * b.x + b2 * c.x, b0 * a.y + b1 * b.y + b2 * c.y);
      const Vec3f k = face_factor[f];
      return {t.x * k.x, t.y * k.y, t.z * k.z};
    }
    if (mode == Shading::textured && face_color[f] == FaceColor::vertex) {
      const Tri& tri = mesh.triangles[f];
      const Vec3f a = vertex_lin[tri[0]], b = vertex_lin[tri[1]], c = vertex_lin[tri[2]];
      const Vec3f k = face_factor[f];
      return {(b0 * a.x + b1 * b.x + b2 * c.x) * k.x, (b0 * a.y + b1 * b.y + b2 * c.y) * k.y,
              (b0 * a.z + b1 * b.z + b2 * c.z) * k.z};
    }
    const Vec3f na = normals->at(f, 0), nb = normals->at(f, 1), nc = normals->at(f, 2);
    Vec3f n = normalized(Vec3f{b0 * na.x + b1 * nb.x + b2 * nc.x, b0 * na.y + b1 * nb.y + b2 * nc.y,
                               b0 * na.z + b1 * nb.z + b2 * nc.z});
    if (mode == Shading::normals)
      return {srgb_to_linear(0.5f * n.x + 0.5f), srgb_to_linear(0.5f * n.y + 0.5f), srgb_to_linear(0.5f * n.z + 0.5f)};
    if (back_face[f]) n = n * -1.f;  // two-sided: light the side the camera sees
    const float lambert = std::max(0.f, dot(n, L));
    const float k = ambient + (1.f - ambient) * lambert;
    const Vec3f albedo = face_factor[f] * 0.8f;
    return albedo * k;
  };

  // 3. Tiles: rasterize, shade, resolve.
  Image img = make_image(W, H, 4, PixelType::u8, ColorSpace::srgb);
  const size_t tiles = raster.tile_count();
  std::vector<uint64_t> tile_covered(tiles, 0);
  std::vector<double> tile_coverage(tiles, 0);
  const int n = sp.count;
  tbb::parallel_for(size_t(0), tiles, [&](size_t bi) {
    int tx, ty, tw, th;
    raster.tile(bi, tx, ty, tw, th);
    std::vector<Sample> samples;
    draw_tile(raster, sp, bi, samples);
    uint64_t covered_px = 0;
    double coverage = 0;
    for (int y = 0; y < th; ++y) {
      uint8_t* row = img.row<uint8_t>(ty + y) + size_t(tx) * 4;
      for (int x = 0; x < tw; ++x) {
        const Sample* s = samples.data() + (size_t(y) * size_t(tw) + size_t(x)) * size_t(n);
        Vec3f sum{0, 0, 0};
        int covered = 0;
        for (int k = 0; k < n; ++k) {
          if (s[k].face == kNoFace) continue;
          sum = sum + shade(s[k]);
          ++covered;
        }
        Vec3f c;
        if (o.transparent) {
          c = covered ? sum * (1.f / float(covered)) : Vec3f{0, 0, 0};
        } else {
          c = (sum + bg_lin * float(n - covered)) * (1.f / float(n));
        }
        uint8_t* p = row + size_t(x) * 4;
        p[0] = encode(c.x), p[1] = encode(c.y), p[2] = encode(c.z);
        p[3] = uint8_t((covered * 255 + n / 2) / n);
        covered_px += covered > 0;
        coverage += double(covered) / n;
      }
    }
    tile_covered[bi] = covered_px;
    tile_coverage[bi] = coverage;
  });

  if (report) {
    *report = {};
    for (size_t i = 0; i < tiles; ++i) report->pixels_covered += tile_covered[i], report->coverage += tile_coverage[i];
    report->triangles_drawn = raster.tris.size();
    report->triangles_clipped = raster.clipped;
    report->textured = any_textured;
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return img;
}

FaceBuffer render_faces(const Mesh& mesh, const Camera& cam, const RenderOptions& o) {
  const SamplePattern sp = sample_pattern(1);
  const Raster raster = prepare(mesh, cam, o);
  FaceBuffer fb;
  fb.width = cam.width, fb.height = cam.height;
  const size_t np = size_t(cam.width) * size_t(cam.height);
  fb.face.assign(np, FaceBuffer::kNoFace);
  fb.depth.assign(np, 0.f), fb.b1.assign(np, 0.f), fb.b2.assign(np, 0.f);
  tbb::parallel_for(size_t(0), raster.tile_count(), [&](size_t bi) {
    int tx, ty, tw, th;
    raster.tile(bi, tx, ty, tw, th);
    std::vector<Sample> samples;
    draw_tile(raster, sp, bi, samples);
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x) {
        const Sample& s = samples[size_t(y) * size_t(tw) + size_t(x)];
        const size_t p = size_t(ty + y) * size_t(cam.width) + size_t(tx + x);
        if (s.face == kNoFace) continue;
        fb.face[p] = s.face, fb.depth[p] = 1.f / s.inv_z, fb.b1[p] = s.b1, fb.b2[p] = s.b2;
      }
  });
  return fb;
}

std::vector<uint32_t> coverage_counts(const Mesh& mesh, const Camera& cam, const RenderOptions& o) {
  const SamplePattern sp = sample_pattern(o.samples);
  const Raster raster = prepare(mesh, cam, o);
  const size_t n = size_t(sp.count);
  std::vector<uint32_t> counts(size_t(cam.width) * size_t(cam.height) * n, 0);
  tbb::parallel_for(size_t(0), raster.tile_count(), [&](size_t bi) {
    int tx, ty, tw, th;
    raster.tile(bi, tx, ty, tw, th);
    for (uint32_t t : raster.bins[bi])
      rasterize(raster.tris[t], sp, tx, ty, tw, th, [&](size_t k, double, double, double) {
        const size_t px = k / n, s = k % n;
        const size_t x = size_t(tx) + px % size_t(tw), y = size_t(ty) + px / size_t(tw);
        ++counts[(y * size_t(cam.width) + x) * n + s];
      });
  });
  return counts;
}

Image contact_sheet(const std::vector<Image>& images, int columns, Vec3f background) {
  if (images.empty()) throw Error("contact sheet: no images");
  const Image& first = images[0];
  for (const Image& im : images)
    if (im.width != first.width || im.height != first.height || im.channels != first.channels || im.type != PixelType::u8)
      throw Error("contact sheet: images differ in size or type");
  const int n = int(images.size());
  const int cols = columns > 0 ? std::min(columns, n) : int(std::ceil(std::sqrt(double(n)) - 1e-9));
  const int rows = (n + cols - 1) / cols;
  const int ch = first.channels;
  Image sheet = make_image(first.width * cols, first.height * rows, ch, PixelType::u8, first.color_space);
  const uint8_t bg[4] = {uint8_t(std::lround(std::clamp(background.x, 0.f, 1.f) * 255)),
                         uint8_t(std::lround(std::clamp(background.y, 0.f, 1.f) * 255)),
                         uint8_t(std::lround(std::clamp(background.z, 0.f, 1.f) * 255)), 0};
  if (ch >= 3)
    for (size_t i = 0; i < sheet.data.size(); i += size_t(ch))
      for (int c = 0; c < ch; ++c) sheet.data[i + size_t(c)] = bg[c];
  for (int i = 0; i < n; ++i) {
    const int ox = (i % cols) * first.width, oy = (i / cols) * first.height;
    for (int y = 0; y < first.height; ++y)
      std::copy_n(images[size_t(i)].row<uint8_t>(y), first.row_bytes(), sheet.row<uint8_t>(oy + y) + size_t(ox) * size_t(ch));
  }
  return sheet;
}

}  // namespace texforge
