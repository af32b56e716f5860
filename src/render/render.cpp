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
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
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
// Interpolation uses planes over pixel coordinates (x, y): screen-space barycentrics
// l_i = la*x + lb*y + lc from the unsnapped vertices (snapping decides coverage only) and
// 1/z = iza*x + izb*y + izc (1/z is linear in screen space).
struct ScreenTri {
  std::array<int64_t, 3> x, y;  // 1/256 pixel: coverage (exact integer edge tests)
  std::array<double, 3> la, lb, lc;
  double iza, izb, izc;
  std::array<double, 3> inv_z;  // 1 / camera depth per vertex
  std::array<Vec3f, 3> bary;    // barycentrics of each vertex on the source face
  uint32_t face;
  bool identity;                // bary is the identity (unclipped, unpermuted)
  int32_t px0, py0, px1, py1;   // pixel bounds (inclusive), clamped to the image

  // Perspective-correct barycentrics (b1, b2) on the source face at pixel point (x, y).
  void source_barycentrics(double x, double y, double& b1, double& b2) const {
    const double w0 = (la[0] * x + lb[0] * y + lc[0]) * inv_z[0];
    const double w1 = (la[1] * x + lb[1] * y + lc[1]) * inv_z[1];
    const double w2 = (la[2] * x + lb[2] * y + lc[2]) * inv_z[2];
    const double r = 1.0 / (w0 + w1 + w2);
    if (identity) {
      b1 = w1 * r, b2 = w2 * r;
      return;
    }
    const double q0 = w0 * r, q1 = w1 * r, q2 = w2 * r;
    b1 = q0 * bary[0].y + q1 * bary[1].y + q2 * bary[2].y;
    b2 = q0 * bary[0].z + q1 * bary[1].z + q2 * bary[2].z;
  }
};

// Fills t's interpolation planes from its snapped vertices x, y and unsnapped u, v (in pixels);
// for a sliver whose unsnapped orientation differs from the snapped one, from the snapped.
void interpolation_planes(ScreenTri& t, const double* u, const double* v) {
  double area = (u[1] - u[0]) * (v[2] - v[0]) - (v[1] - v[0]) * (u[2] - u[0]);
  const double s = 1.0 / double(kSubpixel);
  double su[3], sv[3];
  for (int i = 0; i < 3; ++i) su[i] = double(t.x[size_t(i)]) * s, sv[i] = double(t.y[size_t(i)]) * s;
  const double snapped = (su[1] - su[0]) * (sv[2] - sv[0]) - (sv[1] - sv[0]) * (su[2] - su[0]);
  if (!(area > 1e-3 * snapped)) u = su, v = sv, area = snapped;
  for (int i = 0; i < 3; ++i) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    const double dx = u[b] - u[a], dy = v[b] - v[a];
    t.la[size_t(i)] = -dy / area, t.lb[size_t(i)] = dx / area, t.lc[size_t(i)] = (dy * u[a] - dx * v[a]) / area;
  }
  t.iza = t.izb = t.izc = 0;
  for (int i = 0; i < 3; ++i) {
    t.iza += t.la[size_t(i)] * t.inv_z[size_t(i)];
    t.izb += t.lb[size_t(i)] * t.inv_z[size_t(i)];
    t.izc += t.lc[size_t(i)] * t.inv_z[size_t(i)];
  }
}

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
      double uu[3], vv[3];
      int64_t minx = X[idx[0]], maxx = minx, miny = Y[idx[0]], maxy = miny;
      for (int c = 0; c < 3; ++c) {
        const int i = idx[c];
        t.x[size_t(c)] = X[i], t.y[size_t(c)] = Y[i];
        uu[c] = U[i], vv[c] = V[i];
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
      interpolation_planes(t, uu, vv);
      emit(t, back);
    }
  }
};

// Calls hit(k, x, y) for every sample of the tile (pixel origin tx, ty; size tw x th) that `t`
// covers, with k the sample's index in the tile and (x, y) its position in pixels.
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
  // Edge values step exactly: per sample offsets once, then +A*256 per pixel, +B*256 per row.
  const int n = sp.count;
  int64_t off[16][3], max_off[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < 3; ++i) {
      off[k][i] = A[i] * sp.x[size_t(k)] + B[i] * sp.y[size_t(k)];
      max_off[i] = std::max(max_off[i], off[k][i]);
    }
  int64_t row[3];
  for (int i = 0; i < 3; ++i) row[i] = A[i] * (int64_t(x0) * kSubpixel) + B[i] * (int64_t(y0) * kSubpixel) + C[i];
  for (int py = y0; py <= y1; ++py) {
    int64_t e[3] = {row[0], row[1], row[2]};
    for (int px = x0; px <= x1; ++px) {
      if (e[0] + max_off[0] >= bias[0] && e[1] + max_off[1] >= bias[1] && e[2] + max_off[2] >= bias[2]) {
        const size_t base = (size_t(py - ty) * size_t(tw) + size_t(px - tx)) * size_t(n);
        for (int k = 0; k < n; ++k) {
          if (e[0] + off[k][0] < bias[0] || e[1] + off[k][1] < bias[1] || e[2] + off[k][2] < bias[2]) continue;
          hit(base + size_t(k), px + double(sp.x[size_t(k)]) / double(kSubpixel), py + double(sp.y[size_t(k)]) / double(kSubpixel));
        }
      }
      for (int i = 0; i < 3; ++i) e[i] += A[i] * kSubpixel;
    }
    for (int i = 0; i < 3; ++i) row[i] += B[i] * kSubpixel;
  }
}

// What a sample sees: 1/z of the nearest surface and the screen triangle it belongs to.
struct Sample {
  float inv_z;
  uint32_t tri;
};

// Depth-tested drawing of screen triangle `ti` into a tile's samples: the nearest surface wins;
// ties keep the earlier triangle.
void draw(const ScreenTri& t, uint32_t ti, const SamplePattern& sp, int tx, int ty, int tw, int th, Sample* samples) {
  rasterize(t, sp, tx, ty, tw, th, [&](size_t k, double x, double y) {
    const float iz = float(t.iza * x + t.izb * y + t.izc);
    if (iz > samples[k].inv_z) samples[k] = {iz, ti};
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
// The mesh must have passed validate().
Raster prepare(const Mesh& mesh, const Camera& cam, const RenderOptions& o) {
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
  samples.assign(size_t(tw) * size_t(th) * size_t(sp.count), Sample{0.f, kNoFace});
  for (uint32_t t : r.bins[i]) draw(r.tris[t], t, sp, tx, ty, tw, th, samples.data());
}

// A texture ready for lookups in linear light. Level 0: 8-bit images are read in place through a
// 256-entry table (3 bytes per texel stay cache-friendly); 16-bit and float ones are converted
// once to linear RGB floats. Levels 1..: the mip chain (2x2 box filter in linear light), built on
// the first minified lookup (once, by whichever thread gets there; serially, so no nested
// parallel work runs inside the call_once).
struct MipLevel {
  int width = 0, height = 0;
  std::vector<Vec3f> texels;
};

struct LinearTexture {
  int width = 0, height = 0;
  const uint8_t* bytes = nullptr;  // 8-bit level 0: the image's own pixels
  size_t row_bytes = 0;
  int channels = 0;
  float lut[256];                  // 8-bit code -> linear
  MipLevel base;                   // level 0 when it is not 8-bit
  bool mipmaps = false;
  mutable std::once_flag mips_once;
  mutable std::vector<MipLevel> mips;  // levels 1..; valid after ensure_mips()

  int level_width(int l) const { return l == 0 ? width : mips[size_t(l - 1)].width; }
  int level_height(int l) const { return l == 0 ? height : mips[size_t(l - 1)].height; }
  Vec3f texel(int l, int x, int y) const {
    if (l == 0) {
      if (!bytes) return base.texels[size_t(y) * size_t(width) + size_t(x)];
      const uint8_t* p = bytes + size_t(y) * row_bytes + size_t(x) * size_t(channels);
      if (channels < 3) return {lut[p[0]], lut[p[0]], lut[p[0]]};
      return {lut[p[0]], lut[p[1]], lut[p[2]]};
    }
    const MipLevel& m = mips[size_t(l - 1)];
    return m.texels[size_t(y) * size_t(m.width) + size_t(x)];
  }
  // Number of levels, building the chain first when mipmapping is on.
  int ensure_mips() const {
    if (!mipmaps) return 1;
    std::call_once(mips_once, [this] {
      for (int l = 1; level_width(l - 1) > 1 || level_height(l - 1) > 1; ++l) {
        const int pw = level_width(l - 1), ph = level_height(l - 1);
        MipLevel m{std::max(1, pw / 2), std::max(1, ph / 2), {}};
        m.texels.resize(size_t(m.width) * size_t(m.height));
        for (int y = 0; y < m.height; ++y) {
          const int y0 = std::min(2 * y, ph - 1), y1 = std::min(2 * y + 1, ph - 1);
          for (int x = 0; x < m.width; ++x) {
            const int x0 = std::min(2 * x, pw - 1), x1 = std::min(2 * x + 1, pw - 1);
            const Vec3f sum = texel(l - 1, x0, y0) + texel(l - 1, x1, y0) + texel(l - 1, x0, y1) + texel(l - 1, x1, y1);
            m.texels[size_t(y) * size_t(m.width) + size_t(x)] = sum * 0.25f;
          }
        }
        mips.push_back(std::move(m));
      }
    });
    return int(mips.size()) + 1;
  }
};

// Colour channels only: a texture's alpha does not cut the surface (coverage is geometric).
// as_data: the values are data (a normal map), not colours: never decoded from sRGB.
void linearize(const Image& img, bool mipmaps, LinearTexture& t, bool as_data = false) {
  if (img.empty()) return;
  t.width = img.width, t.height = img.height;
  t.mipmaps = mipmaps;
  const bool srgb = !as_data && img.color_space == ColorSpace::srgb;
  if (img.type == PixelType::u8) {
    t.bytes = img.data.data(), t.row_bytes = img.row_bytes(), t.channels = img.channels;
    for (int i = 0; i < 256; ++i) t.lut[i] = srgb ? srgb_to_linear(float(i) / 255.f) : float(i) / 255.f;
    return;
  }
  t.base = {img.width, img.height, std::vector<Vec3f>(size_t(img.width) * size_t(img.height))};
  const int ch = img.channels;
  tbb::parallel_for(0, img.height, [&](int y) {
    for (int x = 0; x < img.width; ++x) {
      float v[3];
      for (int c = 0; c < 3; ++c) {
        const size_t i = size_t(x) * size_t(ch) + size_t(ch < 3 ? 0 : c);
        float f = img.type == PixelType::u16 ? float(img.row<uint16_t>(y)[i]) / 65535.f : img.row<float>(y)[i];
        if (srgb) f = srgb_to_linear(std::clamp(f, 0.f, 1.f));
        v[c] = f;
      }
      t.base.texels[size_t(y) * size_t(img.width) + size_t(x)] = {v[0], v[1], v[2]};
    }
  });
}

// Bilinear on level l, repeat wrapping, OBJ-style v (row 0 = v 1); texel centres at (i + 0.5) / W.
Vec3f sample_bilinear(const LinearTexture& t, int l, float u, float v) {
  if (!std::isfinite(u) || !std::isfinite(v)) u = v = 0;
  const int W = t.level_width(l), H = t.level_height(l);
  const float x = u * float(W) - 0.5f, y = (1.f - v) * float(H) - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = x - fx0, ay = y - fy0;
  // Repeat wrapping; the modulo only for coordinates outside the texture.
  auto wrap = [](float f, int n) {
    if (f >= 0 && f < float(n)) return int(f);
    const double m = std::fmod(double(f), double(n));
    const int i = int(m < 0 ? m + n : m);
    return i >= n ? 0 : i;
  };
  const int x0 = wrap(fx0, W), y0 = wrap(fy0, H);
  const int x1 = x0 + 1 == W ? 0 : x0 + 1, y1 = y0 + 1 == H ? 0 : y0 + 1;
  const Vec3f a = t.texel(l, x0, y0), b = t.texel(l, x1, y0), c = t.texel(l, x0, y1), d = t.texel(l, x1, y1);
  const Vec3f top = a + (b - a) * ax, bot = c + (d - c) * ax;
  return top + (bot - top) * ay;
}

// Trilinear: `lod` = log2 of the sample footprint in level-0 texels; <= 0 is plain bilinear.
Vec3f sample_texture(const LinearTexture& t, float u, float v, float lod) {
  if (!(lod > 0)) return sample_bilinear(t, 0, u, v);
  const int last = t.ensure_mips() - 1;
  if (last == 0) return sample_bilinear(t, 0, u, v);
  if (lod >= float(last)) return sample_bilinear(t, last, u, v);
  const int l = int(lod);
  const float f = lod - float(l);
  const Vec3f a = sample_bilinear(t, l, u, v), b = sample_bilinear(t, l + 1, u, v);
  return a + (b - a) * f;
}

// sRGB -> linear for the normals view: a 1024-entry table, linearly interpolated (error < 1e-5).
struct SrgbDecoder {
  float table[1026];
  SrgbDecoder() {
    for (int i = 0; i <= 1024; ++i) table[i] = srgb_to_linear(float(i) / 1024.f);
    table[1025] = table[1024];
  }
  float operator()(float c) const {
    const float x = std::clamp(c, 0.f, 1.f) * 1024.f;
    const int i = int(x);
    return table[i] + (table[i + 1] - table[i]) * (x - float(i));
  }
};

// Linear value -> 8-bit sRGB code, rounded exactly as round(linear_to_srgb(v) * 255): the code is
// the number of code boundaries (midpoints between codes, in linear) below v.
struct SrgbEncoder {
  float bounds[256];     // bounds[k]: the linear value where code k+1 starts; bounds[255] = +inf
  uint8_t start[4097];   // the code at linear i / 4096
  SrgbEncoder() {
    for (int k = 0; k < 255; ++k) bounds[k] = srgb_to_linear((float(k) + 0.5f) / 255.f);
    bounds[255] = std::numeric_limits<float>::infinity();
    for (int i = 0; i <= 4096; ++i) start[i] = count(float(i) / 4096.f);
  }
  static uint8_t count_in(const float* b, float v) { return uint8_t(std::upper_bound(b, b + 255, v) - b); }
  uint8_t count(float v) const { return count_in(bounds, v); }
  uint8_t operator()(float v) const {
    if (!(v > 0)) return 0;  // also NaN
    if (v >= 1) return 255;
    unsigned c = start[int(v * 4096.f)];
    while (v >= bounds[c]) ++c;  // at most a step or two: codes are >= 1/4096 apart in linear
    return uint8_t(c);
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
  return turntable_cameras(b, count, std::vector<double>{elevation_deg}, distance_factor, width, height, fov_deg);
}

std::vector<Camera> turntable_cameras(const Bounds& b, int count, const std::vector<double>& elevations,
                                      double distance_factor, int width, int height, double fov_deg) {
  if (count <= 0 || elevations.empty()) throw Error("render: a turntable needs at least one view");
  check_factor(distance_factor);
  const Camera k = orbit_intrinsics(width, height, fov_deg);
  std::vector<OrbitPose> poses;
  double d = 0;
  for (double el : elevations)
    for (int i = 0; i < count; ++i) {
      poses.push_back(orbit_pose(b, 360.0 * i / count, el));
      d = std::max(d, fitting_distance(b, poses.back(), k));
    }
  std::vector<Camera> out;
  for (const OrbitPose& p : poses) out.push_back(place(p, k, distance_factor * d));
  return out;
}

namespace {

// What shading needs, prepared once per mesh + textures + options (and reused across views).
struct Scene {
  const Mesh& mesh;
  const RenderOptions& o;
  std::vector<std::unique_ptr<LinearTexture>> lin_tex;  // per mesh texture, set only for the ones used
  std::vector<int32_t> face_tex;       // per face: texture index or -1
  std::vector<FaceColor> face_color;   // per face (textured mode)
  std::vector<Vec3f> face_factor;      // per face: material base colour factor (linear)
  std::vector<Vec3f> vertex_lin;       // vertex colours in linear light (textured mode)
  CornerAttribute<Vec3f> computed_normals;
  const CornerAttribute<Vec3f>* normals = nullptr;
  std::vector<int32_t> face_normal_tex;     // lit: per face the normal map's texture index or -1
  std::vector<int32_t> face_occlusion_tex;  // lit: per face the occlusion map's texture index or -1
  std::vector<float> face_occlusion_strength;
  CornerAttribute<Vec4f> computed_tangents;
  const CornerAttribute<Vec4f>* tangents = nullptr;
  bool any_textured = false;
  Vec3f bg_lin;

  // The ambient occlusion of face f at barycentrics (b0, b1, b2): glTF's occlusionTexture (red
  // channel, linear), 1 + strength x (ao - 1); 1 where the face has no map.
  float occlusion(size_t f, float b0, float b1, float b2, float lod) const {
    if (face_occlusion_tex.empty() || face_occlusion_tex[f] < 0) return 1.f;
    const LinearTexture& tex = *lin_tex[size_t(face_occlusion_tex[f])];
    const Vec2f ua = mesh.uv.at(f, 0), ub = mesh.uv.at(f, 1), uc = mesh.uv.at(f, 2);
    const Vec3f c = sample_texture(tex, b0 * ua.x + b1 * ub.x + b2 * uc.x, b0 * ua.y + b1 * ub.y + b2 * uc.y, lod);
    const float ao = std::clamp(c.x, 0.f, 1.f);
    return 1.f + face_occlusion_strength[f] * (ao - 1.f);
  }

  // The normal n of face f at barycentrics (b0, b1, b2) bent by its tangent-space normal map, as
  // glTF / MikkTSpace define it: the interpolated (unnormalized) tangent frame, bitangent =
  // sign x cross(n, t), decoded map value 2c - 1 on (t, b, n).
  Vec3f perturb(size_t f, Vec3f n, float b0, float b1, float b2, float lod) const {
    const LinearTexture& tex = *lin_tex[size_t(face_normal_tex[f])];
    const Vec2f ua = mesh.uv.at(f, 0), ub = mesh.uv.at(f, 1), uc = mesh.uv.at(f, 2);
    const Vec3f c = sample_texture(tex, b0 * ua.x + b1 * ub.x + b2 * uc.x, b0 * ua.y + b1 * ub.y + b2 * uc.y, lod);
    const Vec4f ta = tangents->at(f, 0), tb = tangents->at(f, 1), tc = tangents->at(f, 2);
    const Vec3f t{b0 * ta.x + b1 * tb.x + b2 * tc.x, b0 * ta.y + b1 * tb.y + b2 * tc.y, b0 * ta.z + b1 * tb.z + b2 * tc.z};
    const float sign = ta.w < 0 ? -1.f : 1.f;
    const Vec3f b = cross(n, t) * sign;
    const Vec3f m{2 * c.x - 1, 2 * c.y - 1, 2 * c.z - 1};
    const Vec3f out = t * m.x + b * m.y + n * m.z;
    const float len = std::sqrt(dot(out, out));
    return len > 1e-12f && std::isfinite(len) ? out * (1.f / len) : n;
  }
  uint8_t bg_srgb[3];

  Scene(const Mesh& m, const std::vector<Image>& textures, const RenderOptions& opt) : mesh(m), o(opt) {
    validate(mesh, "render");
    const size_t nf = mesh.triangles.size();
    const Shading mode = o.shading;
    lin_tex.resize(textures.size());
    std::vector<uint8_t> tex_used(textures.size(), 0);
    face_tex.assign(nf, -1);
    face_color.assign(nf, FaceColor::lit);
    face_factor.assign(nf, Vec3f{1, 1, 1});
    for (size_t f = 0; f < nf; ++f) {
      int32_t mat = -1;
      if (!mesh.face_segment.empty()) {
        const int32_t s = mesh.face_segment[f];
        if (s >= 0 && size_t(s) < mesh.segments.size()) mat = mesh.segments[size_t(s)].material;
      } else if (mesh.materials.size() == 1) {
        mat = 0;
      }
      if (mat >= 0 && size_t(mat) < mesh.materials.size()) {
        const Material& mt = mesh.materials[size_t(mat)];
        face_factor[f] = {mt.base_color.x, mt.base_color.y, mt.base_color.z};
        const int32_t ti = mt.base_color_texture;
        if (ti >= 0 && size_t(ti) < textures.size() && !textures[size_t(ti)].empty() && !mesh.uv.empty()) {
          face_tex[f] = ti;
          tex_used[size_t(ti)] = 1;
        }
        const int32_t ni = mt.normal_texture;
        if (mode == Shading::lit && ni >= 0 && size_t(ni) < textures.size() && !textures[size_t(ni)].empty() &&
            !mesh.uv.empty()) {
          if (face_normal_tex.empty()) face_normal_tex.assign(nf, -1);
          face_normal_tex[f] = ni;
          tex_used[size_t(ni)] = 1;
        }
        const int32_t oi = mt.occlusion_texture;
        if (mode == Shading::lit && oi >= 0 && size_t(oi) < textures.size() && !textures[size_t(oi)].empty() &&
            !mesh.uv.empty()) {
          if (face_occlusion_tex.empty()) face_occlusion_tex.assign(nf, -1), face_occlusion_strength.assign(nf, 1.f);
          face_occlusion_tex[f] = oi;
          face_occlusion_strength[f] = std::clamp(mt.occlusion_strength, 0.f, 1.f);
          tex_used[size_t(oi)] = 1;
        }
      }
      if (mode == Shading::textured || mode == Shading::lit) {
        face_color[f] = face_tex[f] >= 0 ? FaceColor::texture : !mesh.colors.empty() ? FaceColor::vertex : FaceColor::lit;
        any_textured |= face_color[f] != FaceColor::lit;
      }
    }
    const bool need_normals = mode == Shading::shaded || mode == Shading::normals || mode == Shading::lit ||
                              (mode == Shading::textured &&
                               std::find(face_color.begin(), face_color.end(), FaceColor::lit) != face_color.end());
    normals = &mesh.normal;
    if (need_normals && mesh.normal.empty() && nf > 0) {
      Mesh tmp;
      tmp.positions = mesh.positions;
      tmp.triangles = mesh.triangles;
      compute_normals(tmp);
      computed_normals = std::move(tmp.normal);
      normals = &computed_normals;
    }
    tangents = &mesh.tangent;
    if (!face_normal_tex.empty() && mesh.tangent.empty()) {
      Mesh tmp;
      tmp.positions = mesh.positions;
      tmp.triangles = mesh.triangles;
      tmp.uv = mesh.uv;
      tmp.normal = *normals;
      compute_tangents(tmp);
      computed_tangents = std::move(tmp.tangent);
      tangents = &computed_tangents;
    }
    if (mode == Shading::textured || mode == Shading::lit) {
      for (size_t i = 0; i < textures.size(); ++i)
        if (tex_used[i]) {
          // Normal and occlusion maps hold data (directions, visibility), not colours: never linearized.
          bool is_normal_map = false;
          for (size_t f = 0; f < face_normal_tex.size() && !is_normal_map; ++f)
            is_normal_map = face_normal_tex[f] == int32_t(i);
          for (size_t f = 0; f < face_occlusion_tex.size() && !is_normal_map; ++f)
            is_normal_map = face_occlusion_tex[f] == int32_t(i);
          lin_tex[i] = std::make_unique<LinearTexture>();
          linearize(textures[i], o.mipmaps, *lin_tex[i], is_normal_map);
        }
      if (!mesh.colors.empty()) {
        vertex_lin.resize(mesh.colors.size());
        for (size_t i = 0; i < mesh.colors.size(); ++i)
          vertex_lin[i] = {srgb_to_linear(std::clamp(mesh.colors[i].x, 0.f, 1.f)),
                           srgb_to_linear(std::clamp(mesh.colors[i].y, 0.f, 1.f)),
                           srgb_to_linear(std::clamp(mesh.colors[i].z, 0.f, 1.f))};
      }
    }
    bg_lin = {srgb_to_linear(std::clamp(o.background.x, 0.f, 1.f)), srgb_to_linear(std::clamp(o.background.y, 0.f, 1.f)),
              srgb_to_linear(std::clamp(o.background.z, 0.f, 1.f))};
    const SrgbEncoder encode;
    bg_srgb[0] = encode(bg_lin.x), bg_srgb[1] = encode(bg_lin.y), bg_srgb[2] = encode(bg_lin.z);
  }
};

Image render_view(const Scene& scene, const Camera& cam, RenderReport* report) {
  const auto start = std::chrono::steady_clock::now();
  const RenderOptions& o = scene.o;
  const Mesh& mesh = scene.mesh;
  const SamplePattern sp = sample_pattern(o.samples);
  const Raster raster = prepare(mesh, cam, o);
  const std::vector<uint8_t>& back_face = raster.back_face;
  const int W = cam.width, H = cam.height;
  const Shading mode = o.shading;
  const CornerAttribute<Vec3f>& normals = *scene.normals;

  // Light direction (world, surface -> light).
  Vec3d light = normalized(to_double(o.light_direction));
  if (o.headlight) {
    const Vec3d right{cam.R[0], cam.R[1], cam.R[2]}, down{cam.R[3], cam.R[4], cam.R[5]}, fwd{cam.R[6], cam.R[7], cam.R[8]};
    light = normalized(fwd * -1.0 + down * -0.4 + right * -0.3);
  }
  const Vec3f L{float(light.x), float(light.y), float(light.z)};
  const float ambient = std::clamp(o.ambient, 0.f, 1.f);
  const SrgbEncoder encode;
  const SrgbDecoder decode;
  const double spacing = 1.0 / std::sqrt(double(sp.count));  // between samples, in pixels

  // The colour (linear) of screen triangle ti at pixel point (x, y). `lod` caches the texture
  // footprint per pixel and triangle (the samples of one pixel share it).
  struct LodCache {
    uint32_t tri = kNoFace;
    float lod = 0;
  };
  auto shade = [&](uint32_t ti, double x, double y, LodCache& cache) -> Vec3f {
    if (mode == Shading::mask) return {1, 1, 1};
    const ScreenTri& t = raster.tris[ti];
    const size_t f = t.face;
    double db1, db2;
    t.source_barycentrics(x, y, db1, db2);
    const float b1 = float(db1), b2 = float(db2), b0 = 1.f - b1 - b2;
    const bool coloured = mode == Shading::textured || mode == Shading::lit;
    Vec3f albedo = scene.face_factor[f] * 0.8f;  // lit faces without texture or colours: as `shaded`
    float lod = 0;
    if (coloured && scene.face_color[f] == FaceColor::texture) {
      const Vec2f a = mesh.uv.at(f, 0), b = mesh.uv.at(f, 1), c = mesh.uv.at(f, 2);
      auto uv_at = [&](float q1, float q2) {
        const float q0 = 1.f - q1 - q2;
        return Vec2f{q0 * a.x + q1 * b.x + q2 * c.x, q0 * a.y + q1 * b.y + q2 * c.y};
      };
      const Vec2f uv = uv_at(b1, b2);
      const LinearTexture& tex = *scene.lin_tex[size_t(scene.face_tex[f])];
      if (cache.tri == ti) {
        lod = cache.lod;
      } else if (tex.mipmaps) {
        // The sample's footprint: uv one sample spacing (1/sqrt(n) pixel) away in x and in y.
        double bx1, bx2, by1, by2;
        t.source_barycentrics(x + spacing, y, bx1, bx2);
        t.source_barycentrics(x, y + spacing, by1, by2);
        const Vec2f ux = uv_at(float(bx1), float(bx2)) - uv, uy = uv_at(float(by1), float(by2)) - uv;
        const float W = float(tex.width), H = float(tex.height);
        const float fx = std::hypot(ux.x * W, ux.y * H), fy = std::hypot(uy.x * W, uy.y * H);
        lod = std::log2(std::max(fx, fy));
        cache = {ti, lod};
      }
      const Vec3f col = sample_texture(tex, uv.x, uv.y, lod);
      const Vec3f k = scene.face_factor[f];
      albedo = {col.x * k.x, col.y * k.y, col.z * k.z};
      if (mode == Shading::textured) return albedo;
    } else if (coloured && scene.face_color[f] == FaceColor::vertex) {
      const Tri& tri = mesh.triangles[f];
      const Vec3f a = scene.vertex_lin[tri[0]], b = scene.vertex_lin[tri[1]], c = scene.vertex_lin[tri[2]];
      const Vec3f k = scene.face_factor[f];
      albedo = {(b0 * a.x + b1 * b.x + b2 * c.x) * k.x, (b0 * a.y + b1 * b.y + b2 * c.y) * k.y,
                (b0 * a.z + b1 * b.z + b2 * c.z) * k.z};
      if (mode == Shading::textured) return albedo;
    }
    const Vec3f na = normals.at(f, 0), nb = normals.at(f, 1), nc = normals.at(f, 2);
    Vec3f n = normalized(Vec3f{b0 * na.x + b1 * nb.x + b2 * nc.x, b0 * na.y + b1 * nb.y + b2 * nc.y,
                               b0 * na.z + b1 * nb.z + b2 * nc.z});
    if (mode == Shading::normals)
      return {decode(0.5f * n.x + 0.5f), decode(0.5f * n.y + 0.5f), decode(0.5f * n.z + 0.5f)};
    if (mode == Shading::lit && !scene.face_normal_tex.empty() && scene.face_normal_tex[f] >= 0)
      n = scene.perturb(f, n, b0, b1, b2, lod);
    if (back_face[f]) n = n * -1.f;  // two-sided: light the side the camera sees
    const float lambert = std::max(0.f, dot(n, L));
    // Occlusion darkens the ambient (indirect) term only, as glTF defines it.
    const float ao = mode == Shading::lit ? scene.occlusion(f, b0, b1, b2, lod) : 1.f;
    const float k = ambient * ao + (1.f - ambient) * lambert;
    return albedo * k;
  };

  // 3. Tiles: rasterize, shade, resolve. Pixels no sample covers are the background.
  Image img = make_image(W, H, 4, PixelType::u8, ColorSpace::srgb);
  const uint8_t empty[4] = {uint8_t(o.transparent ? 0 : scene.bg_srgb[0]), uint8_t(o.transparent ? 0 : scene.bg_srgb[1]),
                            uint8_t(o.transparent ? 0 : scene.bg_srgb[2]), 0};
  const size_t tiles = raster.tile_count();
  std::vector<uint64_t> tile_covered(tiles, 0);
  std::vector<double> tile_coverage(tiles, 0);
  const int n = sp.count;
  double sx[16], sy[16];
  for (int k = 0; k < n; ++k) sx[k] = sp.x[size_t(k)] / double(kSubpixel), sy[k] = sp.y[size_t(k)] / double(kSubpixel);
  tbb::enumerable_thread_specific<std::vector<Sample>> buffers;
  tbb::parallel_for(size_t(0), tiles, [&](size_t bi) {
    int tx, ty, tw, th;
    raster.tile(bi, tx, ty, tw, th);
    if (raster.bins[bi].empty()) {
      for (int y = 0; y < th; ++y) {
        uint8_t* row = img.row<uint8_t>(ty + y) + size_t(tx) * 4;
        for (int x = 0; x < tw; ++x) std::copy_n(empty, 4, row + size_t(x) * 4);
      }
      return;
    }
    std::vector<Sample>& samples = buffers.local();
    draw_tile(raster, sp, bi, samples);
    uint64_t covered_px = 0;
    double coverage = 0;
    for (int y = 0; y < th; ++y) {
      uint8_t* row = img.row<uint8_t>(ty + y) + size_t(tx) * 4;
      for (int x = 0; x < tw; ++x) {
        const Sample* s = samples.data() + (size_t(y) * size_t(tw) + size_t(x)) * size_t(n);
        uint8_t* p = row + size_t(x) * 4;
        Vec3f sum{0, 0, 0};
        int covered = 0;
        LodCache cache;
        for (int k = 0; k < n; ++k) {
          if (s[k].tri == kNoFace) continue;
          sum = sum + shade(s[k].tri, tx + x + sx[k], ty + y + sy[k], cache);
          ++covered;
        }
        if (covered == 0) {
          std::copy_n(empty, 4, p);
          continue;
        }
        const Vec3f c = o.transparent ? sum * (1.f / float(covered))
                                      : (sum + scene.bg_lin * float(n - covered)) * (1.f / float(n));
        p[0] = encode(c.x), p[1] = encode(c.y), p[2] = encode(c.z);
        p[3] = uint8_t((covered * 255 + n / 2) / n);
        covered_px += 1;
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
    report->textured = scene.any_textured;
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return img;
}

}  // namespace

Image render(const Mesh& mesh, const Camera& cam, const std::vector<Image>& textures, const RenderOptions& o,
             RenderReport* report) {
  const auto start = std::chrono::steady_clock::now();
  sample_pattern(o.samples);  // options first: a bad sample count is reported before any work
  check_camera(cam);
  const Scene scene(mesh, textures, o);
  Image img = render_view(scene, cam, report);
  if (report) report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return img;
}

std::vector<Image> render_views(const Mesh& mesh, const std::vector<Camera>& cameras, const std::vector<Image>& textures,
                                const RenderOptions& o, std::vector<RenderReport>* reports) {
  sample_pattern(o.samples);
  for (const Camera& c : cameras) check_camera(c);
  const auto start = std::chrono::steady_clock::now();
  const Scene scene(mesh, textures, o);
  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<Image> out;
  if (reports) reports->assign(cameras.size(), {});
  for (size_t i = 0; i < cameras.size(); ++i) {
    out.push_back(render_view(scene, cameras[i], reports ? &(*reports)[i] : nullptr));
    if (reports && i == 0) (*reports)[0].seconds += setup;
  }
  return out;
}

FaceBuffer render_faces(const Mesh& mesh, const Camera& cam, const RenderOptions& o) {
  const SamplePattern sp = sample_pattern(1);
  validate(mesh, "render");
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
        if (s.tri == kNoFace) continue;
        const ScreenTri& t = raster.tris[s.tri];
        double b1, b2;
        t.source_barycentrics(tx + x + 0.5, ty + y + 0.5, b1, b2);
        fb.face[p] = t.face, fb.depth[p] = 1.f / s.inv_z, fb.b1[p] = float(b1), fb.b2[p] = float(b2);
      }
  });
  return fb;
}

std::vector<uint32_t> coverage_counts(const Mesh& mesh, const Camera& cam, const RenderOptions& o) {
  const SamplePattern sp = sample_pattern(o.samples);
  validate(mesh, "render");
  const Raster raster = prepare(mesh, cam, o);
  const size_t n = size_t(sp.count);
  std::vector<uint32_t> counts(size_t(cam.width) * size_t(cam.height) * n, 0);
  tbb::parallel_for(size_t(0), raster.tile_count(), [&](size_t bi) {
    int tx, ty, tw, th;
    raster.tile(bi, tx, ty, tw, th);
    for (uint32_t t : raster.bins[bi])
      rasterize(raster.tris[t], sp, tx, ty, tw, th, [&](size_t k, double, double) {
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
