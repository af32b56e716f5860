// Bake orchestration: texel sampling of the low-poly atlas, ray transfer to the high-poly mesh
// with Embree, per-sample map values, supersample averaging, gutter dilation.
//
// The atlas is processed in 16x16-texel tiles, in parallel (TBB). Each tile rasterizes the
// low-poly triangles binned to it: a sub-texel sample belongs to the first triangle (in index
// order) that contains it, so every sample is baked once and the result does not depend on the
// thread count. A texel that a triangle touches but whose samples all fall outside every triangle
// (a sliver at a chart border) takes one sample at the closest point of the nearest touching
// triangle, so no texel under a chart is left unfilled.
#include "bake/bake.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>

#include "bake/sampling.hpp"
#include "core/error.hpp"
#include "core/tangents.hpp"

namespace texforge {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kTile = 16;

// ---- Embree scene over the high-poly mesh -------------------------------------------------------

class RayScene {
 public:
  explicit RayScene(const Mesh& mesh) {
    device_ = rtcNewDevice("verbose=0");
    if (!device_) throw Error("bake: cannot create the Embree device");
    rtcSetDeviceErrorFunction(device_, &RayScene::on_error, this);
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree-allocated buffers are padded for its SIMD loads; copy rather than share.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.positions.size()));
    auto* t = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(uint32_t), mesh.triangles.size()));
    if (!v || !t) {
      rtcReleaseGeometry(geom);
      check();
      throw Error("bake: Embree could not allocate the high-poly buffers");
    }
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      v[3 * i] = mesh.positions[i].x;
      v[3 * i + 1] = mesh.positions[i].y;
      v[3 * i + 2] = mesh.positions[i].z;
    }
    std::copy_n(reinterpret_cast<const uint32_t*>(mesh.triangles.data()), 3 * mesh.triangles.size(), t);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
    check();
  }
  ~RayScene() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  struct Hit {
    uint32_t prim = RTC_INVALID_GEOMETRY_ID;
    float u = 0, v = 0, t = 0;
    bool valid() const { return prim != RTC_INVALID_GEOMETRY_ID; }
  };

  Hit intersect(Vec3f org, Vec3f dir, float tfar) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
    rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
    rh.ray.tnear = 0.f;
    rh.ray.tfar = tfar;
    rh.ray.time = 0.f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &ctx, &rh);
    Hit h;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) h = {rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar};
    return h;
  }

  bool occluded(Vec3f org, Vec3f dir, float tfar) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = org.x, r.org_y = org.y, r.org_z = org.z;
    r.dir_x = dir.x, r.dir_y = dir.y, r.dir_z = dir.z;
    r.tnear = 0.f;
    r.tfar = tfar;
    r.time = 0.f;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
    rtcOccluded1(scene_, &ctx, &r);
    return r.tfar < 0.f;
  }

 private:
  static void on_error(void* self, RTCError code, const char* message) {
    auto* s = static_cast<RayScene*>(self);
    if (s->error_.empty()) s->error_ = message ? message : "unknown error";
  }
  void check() {
    if (!error_.empty()) throw Error("bake: Embree: " + error_);
  }
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::string error_;
};

// ---- small geometry helpers ---------------------------------------------------------------------

template <typename T>
T interp(const T& a, const T& b, const T& c, float w0, float w1, float w2) {
  return a * w0 + b * w1 + c * w2;
}
Vec4f interp4(Vec4f a, Vec4f b, Vec4f c, float w0, float w1, float w2) {
  return {a.x * w0 + b.x * w1 + c.x * w2, a.y * w0 + b.y * w1 + c.y * w2, a.z * w0 + b.z * w1 + c.z * w2,
          a.w * w0 + b.w * w1 + c.w * w2};
}
Vec3f xyz(Vec4f v) { return {v.x, v.y, v.z}; }

// Coordinates c with c.x*T + c.y*B + c.z*N = n (Cramer's rule), or +Z when the frame is singular.
Vec3f solve_frame(Vec3f T, Vec3f B, Vec3f N, Vec3f n) {
  const float det = dot(T, cross(B, N));
  if (!(std::fabs(det) > 1e-12f)) return {0.f, 0.f, 1.f};
  const float inv = 1.f / det;
  return {dot(n, cross(B, N)) * inv, dot(T, cross(n, N)) * inv, dot(T, cross(B, n)) * inv};
}

// Closest point to p on the 2D triangle (a, b, c), as barycentric weights (Ericson's regions).
std::array<float, 3> closest_barycentric(Vec2f p, Vec2f a, Vec2f b, Vec2f c) {
  const Vec2f ab = b - a, ac = c - a, ap = p - a;
  auto dot2 = [](Vec2f x, Vec2f y) { return x.x * y.x + x.y * y.y; };
  const float d1 = dot2(ab, ap), d2 = dot2(ac, ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vec2f bp = p - b;
  const float d3 = dot2(ab, bp), d4 = dot2(ac, bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const float v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Vec2f cp = p - c;
  const float d5 = dot2(ab, cp), d6 = dot2(ac, cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const float w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const float denom = 1.f / (va + vb + vc);
  const float v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

float bbox_diagonal(const Mesh& m) {
  const Bounds b = bounds(m);
  return m.positions.empty() ? 0.f : length(b.max - b.min);
}

// UV-connected components (faces sharing a uv index), for naming overlapping charts when the
// mesh carries no face_chart.
std::vector<int32_t> uv_components(const Mesh& m) {
  std::vector<uint32_t> parent(m.uv.values.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Tri& t : m.uv.index) {
    const uint32_t a = find(t[0]), b = find(t[1]), c = find(t[2]);
    parent[b] = a;
    parent[find(c)] = a;
  }
  std::vector<int32_t> id(parent.size(), -1), face(m.triangles.size());
  int32_t next = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const uint32_t r = find(m.uv.index[f][0]);
    if (id[r] < 0) id[r] = next++;
    face[f] = id[r];
  }
  return face;
}

// ---- the per-sample context ---------------------------------------------------------------------

struct HighData {
  const Mesh* mesh;
  std::vector<Vec3f> smooth_normal;  // per corner (3 per face) when the mesh has no normals
  std::vector<float> curvature;      // per position, when the curvature map is asked for
  float curvature_scale = 1.f;
  const std::vector<Image>* textures = nullptr;
  std::vector<float> srgb_lut;       // 8-bit sRGB -> linear

  Vec3f normal(uint32_t f, float w0, float w1, float w2) const {
    const Mesh& m = *mesh;
    if (!m.normal.empty())
      return normalized(interp(m.normal.at(f, 0), m.normal.at(f, 1), m.normal.at(f, 2), w0, w1, w2));
    return normalized(interp(smooth_normal[3 * f], smooth_normal[3 * f + 1], smooth_normal[3 * f + 2], w0, w1, w2));
  }
  Vec3f geometric_normal(uint32_t f) const {
    const Tri& t = mesh->triangles[f];
    const Vec3f a = mesh->positions[t[0]], b = mesh->positions[t[1]], c = mesh->positions[t[2]];
    return normalized(cross(b - a, c - a));
  }
  Vec3f position(uint32_t f, float w0, float w1, float w2) const {
    const Tri& t = mesh->triangles[f];
    return interp(mesh->positions[t[0]], mesh->positions[t[1]], mesh->positions[t[2]], w0, w1, w2);
  }
  // Linear RGB of the high-poly surface: base-colour texture x factor, else vertex colours, else
  // the material factor, else white.
  Vec3f color(uint32_t f, float w0, float w1, float w2) const;
};

int32_t face_material(const Mesh& m, uint32_t f) {
  if (!m.face_segment.empty()) {
    const int32_t s = m.face_segment[f];
    if (s >= 0 && size_t(s) < m.segments.size()) return m.segments[s].material;
    return -1;
  }
  return m.materials.size() == 1 ? 0 : -1;
}

Vec3f HighData::color(uint32_t f, float w0, float w1, float w2) const {
  const Mesh& m = *mesh;
  const int32_t mi = face_material(m, f);
  const Material* mat = mi >= 0 && size_t(mi) < m.materials.size() ? &m.materials[mi] : nullptr;
  // glTF's baseColorFactor is linear; OBJ Kd is taken the same way.
  const Vec3f factor = mat ? Vec3f{mat->base_color.x, mat->base_color.y, mat->base_color.z} : Vec3f{1, 1, 1};
  if (mat && mat->base_color_texture >= 0 && textures && size_t(mat->base_color_texture) < textures->size() &&
      !m.uv.empty()) {
    const Image& img = (*textures)[mat->base_color_texture];
    if (!img.empty()) {
      const Vec2f uv = m.uv.at(f, 0) * w0 + m.uv.at(f, 1) * w1 + m.uv.at(f, 2) * w2;
      const Vec3f c = sample_bilinear_linear(img, uv.x, uv.y, srgb_lut);
      return {c.x * factor.x, c.y * factor.y, c.z * factor.z};
    }
  }
  if (!m.colors.empty()) {
    const Tri& t = m.triangles[f];
    Vec3f c{0, 0, 0};
    const float w[3] = {w0, w1, w2};
    for (int k = 0; k < 3; ++k) {
      const Vec4f v = m.colors[t[k]];
      c = c + Vec3f{srgb_to_linear(v.x), srgb_to_linear(v.y), srgb_to_linear(v.z)} * w[k];
    }
    return c;
  }
  return factor;
}

struct LowData {
  const Mesh* mesh;
  const Mesh* cage;
  bool need_tangent;
};

// Per-map accumulators for one texel.
struct Accum {
  float v[8 * 3] = {};  // up to 8 maps x 3 channels
  int hits = 0;
};

}  // namespace

std::optional<BakeMap> parse_bake_map(std::string_view name) {
  for (int i = 0; i <= int(BakeMap::color); ++i)
    if (bake_map_name(BakeMap(i)) == name) return BakeMap(i);
  if (name == "tangent-normal") return BakeMap::normal;
  if (name == "occlusion") return BakeMap::ao;
  if (name == "displacement") return BakeMap::height;
  if (name == "base-color" || name == "colour") return BakeMap::color;
  return std::nullopt;
}

std::string_view bake_map_name(BakeMap map) {
  switch (map) {
    case BakeMap::normal: return "normal";
    case BakeMap::object_normal: return "object-normal";
    case BakeMap::ao: return "ao";
    case BakeMap::height: return "height";
    case BakeMap::position: return "position";
    case BakeMap::curvature: return "curvature";
    case BakeMap::thickness: return "thickness";
    case BakeMap::color: return "color";
  }
  return "?";
}

std::vector<std::string_view> bake_map_names() {
  std::vector<std::string_view> names;
  for (int i = 0; i <= int(BakeMap::color); ++i) names.push_back(bake_map_name(BakeMap(i)));
  return names;
}

static int map_channels(BakeMap m) {
  switch (m) {
    case BakeMap::ao:
    case BakeMap::height:
    case BakeMap::curvature:
    case BakeMap::thickness: return 1;
    default: return 3;
  }
}

BakeReport bake(const Mesh& high, Mesh& low, const BakeOptions& o, const ProgressCallback& progress) {
  const auto t_setup = Clock::now();
  if (high.triangles.empty()) throw Error("bake: the high-poly mesh has no triangles");
  if (low.triangles.empty()) throw Error("bake: the low-poly mesh has no triangles");
  if (low.uv.empty()) throw Error("bake: the low-poly mesh has no UVs (unwrap it first)");
  if (o.width <= 0 || o.height <= 0 || o.width > 32768 || o.height > 32768)
    throw Error("bake: resolution must be between 1 and 32768");
  if (o.maps.empty()) throw Error("bake: no maps asked for");
  const int grid = int(std::lround(std::sqrt(double(std::max(o.samples, 1)))));
  if (o.samples < 1 || grid * grid != o.samples || grid > 8)
    throw Error("bake: --samples must be a square number from 1 to 64 (1, 4, 9, 16, ...)");
  if (o.ao_rays < 1 || o.ao_rays > 4096) throw Error("bake: --ao-rays must be between 1 and 4096");
  if (!(o.ray_distance >= 0.f) || !std::isfinite(o.ray_distance)) throw Error("bake: ray distance must be >= 0");
  if (o.cage) {
    if (o.cage->triangles != low.triangles || o.cage->positions.size() != low.positions.size())
      throw Error("bake: the cage must have the low-poly mesh's vertices and triangles (same count and order)");
  }

  std::vector<BakeMap> maps;
  for (BakeMap m : o.maps)
    if (std::find(maps.begin(), maps.end(), m) == maps.end()) maps.push_back(m);
  auto has = [&](BakeMap m) { return std::find(maps.begin(), maps.end(), m) != maps.end(); };

  BakeReport report;
  const float low_diag = bbox_diagonal(low), high_diag = bbox_diagonal(high);
  const float dist = o.ray_distance > 0.f ? o.ray_distance : 0.01f * low_diag;
  const float ao_dist = o.ao_distance > 0.f ? o.ao_distance : 0.1f * high_diag;
  const float thick_dist = o.thickness_distance > 0.f ? o.thickness_distance : high_diag;
  const float eps = 1e-5f * std::max(low_diag, high_diag);
  report.ray_distance = dist;

  // Low-poly frames: normals always, MikkTSpace tangents for the tangent-space map.
  if (low.normal.empty()) compute_normals(low);
  if (has(BakeMap::normal) && low.tangent.empty()) compute_tangents(low);

  HighData hd;
  hd.mesh = &high;
  hd.textures = o.high_textures;
  hd.srgb_lut.resize(256);
  for (int i = 0; i < 256; ++i) hd.srgb_lut[i] = srgb_to_linear(i / 255.f);
  if (high.normal.empty() || has(BakeMap::curvature)) {
    Mesh tmp;
    tmp.positions = high.positions;
    tmp.triangles = high.triangles;
    compute_normals(tmp);
    if (high.normal.empty()) {
      hd.smooth_normal.resize(3 * high.triangles.size());
      for (size_t f = 0; f < high.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k) hd.smooth_normal[3 * f + k] = tmp.normal.at(f, k);
    }
    if (has(BakeMap::curvature)) {
      hd.curvature = vertex_curvature(tmp);
      hd.curvature_scale = robust_scale(hd.curvature);
    }
  }
  if (has(BakeMap::color) && high.materials.empty() && high.colors.empty())
    report.warnings.push_back("the high-poly mesh has no texture, vertex colours or material: the colour map is white");

  RayScene scene(high);
  report.seconds_setup = seconds_since(t_setup);
  const auto t_transfer = Clock::now();

  // Bin low-poly triangles into tiles by their (1-texel expanded) pixel bounding box.
  const int W = o.width, H = o.height;
  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile;
  const size_t n_tiles = size_t(tiles_x) * tiles_y;
  std::vector<std::array<Vec2f, 3>> px(low.triangles.size());
  std::vector<uint32_t> bin_start(n_tiles + 1, 0);
  auto tile_range = [&](const std::array<Vec2f, 3>& p, int& tx0, int& ty0, int& tx1, int& ty1) {
    float x0 = std::min({p[0].x, p[1].x, p[2].x}), x1 = std::max({p[0].x, p[1].x, p[2].x});
    float y0 = std::min({p[0].y, p[1].y, p[2].y}), y1 = std::max({p[0].y, p[1].y, p[2].y});
    if (!(x1 >= -1.f && y1 >= -1.f && x0 <= W + 1.f && y0 <= H + 1.f)) return false;  // also NaN
    tx0 = std::clamp(int(std::floor(x0 - 1.f)), 0, W - 1) / kTile;
    tx1 = std::clamp(int(std::floor(x1 + 1.f)), 0, W - 1) / kTile;
    ty0 = std::clamp(int(std::floor(y0 - 1.f)), 0, H - 1) / kTile;
    ty1 = std::clamp(int(std::floor(y1 + 1.f)), 0, H - 1) / kTile;
    return true;
  };
  for (size_t f = 0; f < low.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Vec2f uv = low.uv.at(f, k);
      px[f][k] = {uv.x * float(W), (1.f - uv.y) * float(H)};
    }
    int tx0, ty0, tx1, ty1;
    if (!tile_range(px[f], tx0, ty0, tx1, ty1)) continue;
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) ++bin_start[size_t(ty) * tiles_x + tx + 1];
  }
  std::partial_sum(bin_start.begin(), bin_start.end(), bin_start.begin());
  std::vector<uint32_t> bins(bin_start.back());
  {
    std::vector<uint32_t> fill(bin_start.begin(), bin_start.end() - 1);
    for (size_t f = 0; f < low.triangles.size(); ++f) {
      int tx0, ty0, tx1, ty1;
      if (!tile_range(px[f], tx0, ty0, tx1, ty1)) continue;
      for (int ty = ty0; ty <= ty1; ++ty)
        for (int tx = tx0; tx <= tx1; ++tx) bins[fill[size_t(ty) * tiles_x + tx]++] = uint32_t(f);
    }
  }
  const std::vector<int32_t> chart_of = !low.face_chart.empty() ? low.face_chart : uv_components(low);

  // Output images (f32) and coverage.
  std::vector<Image> images;
  std::vector<int> slot(int(BakeMap::color) + 1, -1);
  for (BakeMap m : maps) {
    slot[int(m)] = int(images.size());
    images.push_back(make_image(W, H, map_channels(m), PixelType::f32, ColorSpace::linear));
  }
  report.coverage.assign(size_t(W) * H, 0);

  const int S = grid * grid;
  std::atomic<uint64_t> rays{0}, missed{0}, total{0}, covered{0};
  std::atomic<size_t> tiles_done{0};
  std::mutex overlap_mutex, progress_mutex;
  std::map<std::pair<int32_t, int32_t>, uint64_t> overlaps;

  const bool need_hit_normal = has(BakeMap::normal) || has(BakeMap::object_normal) || has(BakeMap::ao) ||
                               has(BakeMap::thickness);

  auto process_tile = [&](size_t tile) {
    const int tx = int(tile % tiles_x), ty = int(tile / tiles_x);
    const int x0 = tx * kTile, y0 = ty * kTile;
    const int x1 = std::min(x0 + kTile, W), y1 = std::min(y0 + kTile, H);
    const int tw = x1 - x0, th = y1 - y0;
    struct SampleRef {
      int32_t face = -1;
      float w1 = 0, w2 = 0;
    };
    std::vector<SampleRef> samples(size_t(tw) * th * S);
    std::vector<SampleRef> fallback(size_t(tw) * th);
    std::vector<float> fallback_d(size_t(tw) * th, std::numeric_limits<float>::infinity());
    std::map<std::pair<int32_t, int32_t>, uint64_t> local_overlaps;

    for (uint32_t bi = bin_start[tile]; bi < bin_start[tile + 1]; ++bi) {
      const uint32_t f = bins[bi];
      const auto& p = px[f];
      const float area = cross(p[1] - p[0], p[2] - p[0]);
      const bool degenerate = !(std::fabs(area) > 1e-12f);
      const float inv = degenerate ? 0.f : 1.f / area;
      const int bx0 = std::max(x0, int(std::floor(std::min({p[0].x, p[1].x, p[2].x}) - 1.f)));
      const int bx1 = std::min(x1 - 1, int(std::floor(std::max({p[0].x, p[1].x, p[2].x}) + 1.f)));
      const int by0 = std::max(y0, int(std::floor(std::min({p[0].y, p[1].y, p[2].y}) - 1.f)));
      const int by1 = std::min(y1 - 1, int(std::floor(std::max({p[0].y, p[1].y, p[2].y}) + 1.f)));
      for (int y = by0; y <= by1; ++y)
        for (int x = bx0; x <= bx1; ++x) {
          const size_t ti = size_t(y - y0) * tw + (x - x0);
          bool inside_any = false;
          if (!degenerate) {
            for (int s = 0; s < S; ++s) {
              const Vec2f q{x + (float(s % grid) + 0.5f) / grid, y + (float(s / grid) + 0.5f) / grid};
              const float w1 = cross(q - p[0], p[2] - p[0]) * inv;  // weight of p[1]
              const float w2 = cross(p[1] - p[0], q - p[0]) * inv;   // weight of p[2]
              const float w0 = 1.f - w1 - w2;
              if (w0 < 0.f || w1 < 0.f || w2 < 0.f) continue;
              inside_any = true;
              SampleRef& r = samples[ti * S + s];
              if (r.face < 0) {
                r = {int32_t(f), w1, w2};
              } else if (chart_of[r.face] != chart_of[f] && w0 > 1e-4f && w1 > 1e-4f && w2 > 1e-4f) {
                ++local_overlaps[{std::min(chart_of[r.face], chart_of[f]), std::max(chart_of[r.face], chart_of[f])}];
              }
            }
          }
          if (!inside_any) {
            const Vec2f c{x + 0.5f, y + 0.5f};
            const auto b = closest_barycentric(c, p[0], p[1], p[2]);
            const Vec2f q = p[0] * b[0] + p[1] * b[1] + p[2] * b[2];
            const float d = std::hypot(q.x - c.x, q.y - c.y);
            if (d <= 0.7072f && d < fallback_d[ti]) {
              fallback_d[ti] = d;
              fallback[ti] = {int32_t(f), b[1], b[2]};
            }
          }
        }
    }
    if (!local_overlaps.empty()) {
      std::lock_guard lock(overlap_mutex);
      for (auto& [k, v] : local_overlaps) overlaps[k] += v;
    }

    uint64_t n_rays = 0, n_missed = 0, n_total = 0, n_covered = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const size_t ti = size_t(y - y0) * tw + (x - x0);
        SampleRef list[64];
        int k = 0;
        for (int s = 0; s < S; ++s)
          if (samples[ti * S + s].face >= 0) list[k++] = samples[ti * S + s];
        if (k == 0 && fallback[ti].face >= 0) list[k++] = fallback[ti];
        if (k == 0) continue;
        ++n_covered;
        const size_t texel = size_t(y) * W + x;
        report.coverage[texel] = 1;
        Accum acc;
        const int side_rays = std::max(1, o.ao_rays / k);
        for (int si = 0; si < k; ++si) {
          const SampleRef& r = list[si];
          const uint32_t f = uint32_t(r.face);
          const float w1 = r.w1, w2 = r.w2, w0 = 1.f - w1 - w2;
          const Tri& t = low.triangles[f];
          const Vec3f p = interp(low.positions[t[0]], low.positions[t[1]], low.positions[t[2]], w0, w1, w2);
          const Vec3f nN = interp(low.normal.at(f, 0), low.normal.at(f, 1), low.normal.at(f, 2), w0, w1, w2);
          const Vec3f n = normalized(nN);
          // Transfer ray(s): nearest hit to the low-poly surface, signed along n.
          RayScene::Hit hit;
          float signed_t = 0.f;
          if (o.cage) {
            const Vec3f c = interp(o.cage->positions[t[0]], o.cage->positions[t[1]], o.cage->positions[t[2]], w0, w1, w2);
            const Vec3f d = p - c;
            const float L = length(d);
            if (L > eps) {
              hit = scene.intersect(c, d * (1.f / L), 2.f * L);
              ++n_rays;
              if (hit.valid()) signed_t = L - hit.t;
            }
          }
          if (!o.cage || !hit.valid()) {
            const RayScene::Hit fwd = scene.intersect(p - n * eps, n, dist + eps);
            const float fwd_t = fwd.valid() ? fwd.t - eps : std::numeric_limits<float>::infinity();
            const RayScene::Hit bwd = scene.intersect(p + n * eps, n * -1.f, std::min(dist, std::fabs(fwd_t)) + eps);
            n_rays += 2;
            const float bwd_t = bwd.valid() ? bwd.t - eps : std::numeric_limits<float>::infinity();
            if (fwd.valid() && std::fabs(fwd_t) <= std::fabs(bwd_t)) {
              hit = fwd;
              signed_t = fwd_t;
            } else if (bwd.valid()) {
              hit = bwd;
              signed_t = -bwd_t;
            }
          }
          ++n_total;
          if (!hit.valid()) {
            ++n_missed;
            continue;
          }
          ++acc.hits;
          const uint32_t hf = hit.prim;
          const float h0 = 1.f - hit.u - hit.v, h1 = hit.u, h2 = hit.v;
          const Vec3f hp = hd.position(hf, h0, h1, h2);
          const Vec3f hn = need_hit_normal ? hd.normal(hf, h0, h1, h2) : Vec3f{0, 0, 1};
          for (BakeMap m : maps) {
            float* a = acc.v + 3 * slot[int(m)];
            switch (m) {
              case BakeMap::normal: {
                const Vec4f tg = interp4(low.tangent.at(f, 0), low.tangent.at(f, 1), low.tangent.at(f, 2), w0, w1, w2);
                const float sign = low.tangent.at(f, 0).w < 0.f ? -1.f : 1.f;
                const Vec3f T = xyz(tg);
                const Vec3f B = cross(nN, T) * sign;
                const Vec3f c = normalized(solve_frame(T, B, nN, hn));
                a[0] += c.x, a[1] += c.y, a[2] += c.z;
                break;
              }
              case BakeMap::object_normal: a[0] += hn.x, a[1] += hn.y, a[2] += hn.z; break;
              case BakeMap::height: a[0] += signed_t; break;
              case BakeMap::position: a[0] += hp.x, a[1] += hp.y, a[2] += hp.z; break;
              case BakeMap::curvature: {
                const Tri& ht = high.triangles[hf];
                a[0] += hd.curvature[ht[0]] * h0 + hd.curvature[ht[1]] * h1 + hd.curvature[ht[2]] * h2;
                break;
              }
              case BakeMap::color: {
                const Vec3f c = hd.color(hf, h0, h1, h2);
                a[0] += c.x, a[1] += c.y, a[2] += c.z;
                break;
              }
              case BakeMap::ao: {
                Vec3f ng = hd.geometric_normal(hf);
                if (dot(ng, hn) < 0.f) ng = ng * -1.f;
                const Vec3f org = hp + ng * (4.f * eps);
                const Frame fr = make_frame(hn);
                const Vec2f rot = texel_rotation(o.seed, uint32_t(texel), uint32_t(si));
                int open = 0, valid = 0;
                for (int i = 0; i < side_rays; ++i) {
                  const Vec3f d = fr.to_world(cosine_direction(hammersley(i, side_rays, rot)));
                  if (dot(d, ng) <= 0.f) continue;
                  ++valid;
                  if (!scene.occluded(org, d, ao_dist)) ++open;
                }
                n_rays += side_rays;
                a[0] += valid ? float(open) / float(valid) : 1.f;
                break;
              }
              case BakeMap::thickness: {
                Vec3f ng = hd.geometric_normal(hf);
                if (dot(ng, hn) < 0.f) ng = ng * -1.f;
                const Vec3f org = hp - ng * (4.f * eps);
                const Frame fr = make_frame(hn * -1.f);
                const Vec2f rot = texel_rotation(o.seed ^ 0x9e3779b9u, uint32_t(texel), uint32_t(si));
                float sum = 0.f;
                for (int i = 0; i < side_rays; ++i) {
                  const Vec3f d = fr.to_world(cosine_direction(hammersley(i, side_rays, rot)));
                  const RayScene::Hit th = scene.intersect(org, d, thick_dist);
                  sum += th.valid() ? th.t : thick_dist;
                }
                n_rays += side_rays;
                a[0] += sum / float(side_rays);
                break;
              }
            }
          }
        }
        // Average the samples that hit; texels whose samples all missed get neutral values.
        for (BakeMap m : maps) {
          Image& img = images[slot[int(m)]];
          float* dst = img.row<float>(y) + size_t(x) * img.channels;
          const float* a = acc.v + 3 * slot[int(m)];
          if (acc.hits == 0) {
            const Tri& t = low.triangles[list[0].face];
            const float w1 = list[0].w1, w2 = list[0].w2, w0 = 1.f - w1 - w2;
            const Vec3f n = normalized(interp(low.normal.at(list[0].face, 0), low.normal.at(list[0].face, 1),
                                              low.normal.at(list[0].face, 2), w0, w1, w2));
            const Vec3f p = interp(low.positions[t[0]], low.positions[t[1]], low.positions[t[2]], w0, w1, w2);
            switch (m) {
              case BakeMap::normal: dst[0] = 0.5f, dst[1] = 0.5f, dst[2] = 1.f; break;
              case BakeMap::object_normal: dst[0] = n.x * .5f + .5f, dst[1] = n.y * .5f + .5f, dst[2] = n.z * .5f + .5f; break;
              case BakeMap::ao: dst[0] = 1.f; break;
              case BakeMap::height: dst[0] = 0.f; break;
              case BakeMap::position: dst[0] = p.x, dst[1] = p.y, dst[2] = p.z; break;
              case BakeMap::curvature: dst[0] = 0.5f; break;
              case BakeMap::thickness: dst[0] = thick_dist; break;
              case BakeMap::color: dst[0] = dst[1] = dst[2] = 0.f; break;
            }
            continue;
          }
          const float inv = 1.f / float(acc.hits);
          switch (m) {
            case BakeMap::normal:
            case BakeMap::object_normal: {
              Vec3f v = normalized(Vec3f{a[0], a[1], a[2]});
              if (m == BakeMap::normal && o.convention == NormalConvention::directx) v.y = -v.y;
              dst[0] = v.x * .5f + .5f, dst[1] = v.y * .5f + .5f, dst[2] = v.z * .5f + .5f;
              break;
            }
            case BakeMap::curvature:
              dst[0] = std::clamp(0.5f + 0.5f * a[0] * inv / hd.curvature_scale, 0.f, 1.f);
              break;
            default:
              for (int c = 0; c < img.channels; ++c) dst[c] = a[c] * inv;
          }
        }
      }
    rays += n_rays, missed += n_missed, total += n_total, covered += n_covered;
    const size_t done = ++tiles_done;
    if (progress && (done % 64 == 0 || done == n_tiles)) {
      std::lock_guard lock(progress_mutex);
      texforge::report(progress, "baking", double(done) / double(n_tiles));
    }
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n_tiles, 4), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) process_tile(t);
  });
  report.rays = rays, report.missed_samples = missed, report.total_samples = total, report.covered_texels = covered;
  report.seconds_transfer = seconds_since(t_transfer);

  for (auto& [k, v] : overlaps)
    report.warnings.push_back("low-poly UV charts " + std::to_string(k.first) + " and " + std::to_string(k.second) +
                              " overlap (" + std::to_string(v) + " samples): their texels hold only one of them");
  if (report.total_samples > 0 && double(report.missed_samples) > 0.05 * double(report.total_samples))
    report.warnings.push_back(std::to_string(int(std::round(100.0 * double(report.missed_samples) / double(report.total_samples)))) +
                              "% of the samples found no high-poly surface within the ray distance " + std::to_string(dist) +
                              ": do the meshes overlap? (raise --ray-distance or give a --cage)");

  // Value ranges over covered texels, then gutters.
  const auto t_dilate = Clock::now();
  for (BakeMap m : maps) {
    BakedMap out{m, std::move(images[slot[int(m)]])};
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    const float* v = out.image.row<float>(0);
    const int ch = out.image.channels;
    for (size_t i = 0; i < report.coverage.size(); ++i)
      if (report.coverage[i])
        for (int c = 0; c < ch; ++c) lo = std::min(lo, v[i * ch + c]), hi = std::max(hi, v[i * ch + c]);
    if (m == BakeMap::curvature) lo = -hd.curvature_scale, hi = hd.curvature_scale;
    out.value_min = std::isfinite(lo) ? lo : 0.f;
    out.value_max = std::isfinite(hi) ? hi : 0.f;
    dilate_gutters(out.image, report.coverage, o.padding);
    report.maps.push_back(std::move(out));
  }
  report.seconds_dilate = seconds_since(t_dilate);
  return report;
}

}  // namespace texforge
