// Bake orchestration: ray transfer to the high-poly mesh with Embree for the samples of every
// atlas tile (raster/texels.hpp gives them: tiles in parallel, each sample owned by one
// triangle, border texels never left empty), per-sample map values, supersample averaging,
// gutter dilation.
#include "bake/bake.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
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
#include "raycast/raycast.hpp"
#include "raster/texels.hpp"

namespace texforge {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }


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

float bbox_diagonal(const Mesh& m) {
  const Bounds b = bounds(m);
  return m.positions.empty() ? 0.f : length(b.max - b.min);
}

// ---- the per-sample context ---------------------------------------------------------------------

struct HighData {
  const Mesh* mesh;
  std::vector<Vec3f> smooth_normal;  // per position (index = triangles) when the mesh has no normals
  std::vector<float> curvature;      // per position, when the curvature map is asked for
  float curvature_scale = 1.f;
  const std::vector<Image>* textures = nullptr;
  std::vector<float> srgb_lut;       // 8-bit sRGB -> linear

  Vec3f normal(uint32_t f, float w0, float w1, float w2) const {
    const Mesh& m = *mesh;
    if (!m.normal.empty())
      return normalized(interp(m.normal.at(f, 0), m.normal.at(f, 1), m.normal.at(f, 2), w0, w1, w2));
    const Tri& t = m.triangles[f];
    return normalized(interp(smooth_normal[t[0]], smooth_normal[t[1]], smooth_normal[t[2]], w0, w1, w2));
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
    if (has(BakeMap::curvature)) {
      hd.curvature = vertex_curvature(tmp);
      hd.curvature_scale = robust_scale(hd.curvature);
    }
    if (high.normal.empty()) hd.smooth_normal = std::move(tmp.normal.values);  // one per position
  }
  if (has(BakeMap::color) && high.materials.empty() && high.colors.empty())
    report.warnings.push_back("the high-poly mesh has no texture, vertex colours or material: the colour map is white");

  // The faster BVH build when the high gets few rays per triangle (measured on a 2M-triangle high
  // baked at 2048^2: build 1.07 -> 0.33 s CPU, rays 1.58 -> 1.86 s; on a 69k one at 1024^2 or
  // 2048^2 the SAH build is the faster whole). Expected rays: ~2 per texel sample, plus the
  // occlusion / thickness rays.
  const double texel_samples = double(o.width) * double(o.height) * double(o.samples);
  const double expected_rays =
      texel_samples * (2.0 + (has(BakeMap::ao) ? o.ao_rays : 0) + (has(BakeMap::thickness) ? o.ao_rays : 0));
  const RayCaster scene(high, 5.0 * double(high.triangles.size()) > expected_rays ? RayCaster::Build::fast
                                                                                  : RayCaster::Build::medium);
  report.seconds_setup = seconds_since(t_setup);
  const auto t_transfer = Clock::now();

  const int W = o.width, H = o.height;
  // Output images (f32) and coverage.
  std::vector<Image> images;
  std::vector<int> slot(int(BakeMap::color) + 1, -1);
  for (BakeMap m : maps) {
    slot[int(m)] = int(images.size());
    images.push_back(make_image(W, H, map_channels(m), PixelType::f32, ColorSpace::linear));
  }
  report.coverage.assign(size_t(W) * H, 0);

  std::atomic<uint64_t> rays{0}, missed{0}, total{0}, covered{0};

  const bool need_hit_normal = has(BakeMap::normal) || has(BakeMap::object_normal) || has(BakeMap::ao) ||
                               has(BakeMap::thickness);

  // Per-thread buffers, reused from tile to tile.
  struct Scratch {
    std::vector<float> signed_ts;
    std::vector<uint32_t> todo;
    std::vector<Vec3f> sp, sn;
    std::vector<RayCaster::Hit> hits, fwd, cast_hits;
    std::vector<RayCaster::Ray> stream;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;

  auto process_tile = [&](const TexelTile& tile) {
    Scratch& sc = scratch.local();
    const std::vector<TexelSample>& list = tile.samples;
    const std::vector<uint32_t>& texel_start = tile.start;
    const std::vector<uint32_t>& texel_index = tile.texel;
    const size_t M = list.size();
    uint64_t n_rays = 0, n_missed = 0, n_total = 0, n_covered = 0;
    // Transfer rays, as streams (Embree traces coherent neighbours together): with a cage, cage
    // -> low; otherwise (and where the cage ray finds nothing) forward along n, then backward no
    // farther than the forward hit. The hit nearest the low-poly surface wins, signed along n.
    std::vector<Vec3f>& sp = sc.sp;
    std::vector<Vec3f>& sn = sc.sn;
    sp.resize(M), sn.resize(M);
    for (size_t i = 0; i < M; ++i) {
      const TexelSample& r = list[i];
      const uint32_t f = r.face;
      const float w1 = r.w1, w2 = r.w2, w0 = 1.f - w1 - w2;
      const Tri& t = low.triangles[f];
      sp[i] = interp(low.positions[t[0]], low.positions[t[1]], low.positions[t[2]], w0, w1, w2);
      sn[i] = normalized(interp(low.normal.at(f, 0), low.normal.at(f, 1), low.normal.at(f, 2), w0, w1, w2));
    }
    std::vector<RayCaster::Hit>& hits = sc.hits;
    std::vector<float>& signed_ts = sc.signed_ts;
    std::vector<RayCaster::Ray>& stream = sc.stream;
    std::vector<uint32_t>& todo = sc.todo;  // samples that still need the two-sided search
    hits.assign(M, RayCaster::Hit{});
    signed_ts.assign(M, 0.f);
    if (stream.size() < M) stream.resize(M);
    todo.clear();
    if (o.cage) {
      std::vector<float> len(M, 0.f);
      std::vector<uint32_t> cast;
      for (size_t i = 0; i < M; ++i) {
        const TexelSample& r = list[i];
        const Tri& t = low.triangles[r.face];
        const float w1 = r.w1, w2 = r.w2, w0 = 1.f - w1 - w2;
        const Vec3f c = interp(o.cage->positions[t[0]], o.cage->positions[t[1]], o.cage->positions[t[2]], w0, w1, w2);
        const Vec3f d = sp[i] - c;
        len[i] = length(d);
        if (len[i] > eps) {
          stream[cast.size()] = {c, d * (1.f / len[i]), 2.f * len[i]};
          cast.push_back(uint32_t(i));
        } else {
          todo.push_back(uint32_t(i));
        }
      }
      sc.cast_hits.resize(cast.size());
      scene.intersect(stream.data(), sc.cast_hits.data(), cast.size());
      n_rays += cast.size();
      for (size_t j = 0; j < cast.size(); ++j) {
        const uint32_t i = cast[j];
        hits[i] = sc.cast_hits[j];
        if (hits[i].valid()) signed_ts[i] = len[i] - hits[i].t;
        else todo.push_back(i);
      }
      std::sort(todo.begin(), todo.end());
    } else {
      for (size_t i = 0; i < M; ++i) todo.push_back(uint32_t(i));
    }
    if (!todo.empty()) {
      const size_t K = todo.size();
      for (size_t j = 0; j < K; ++j) stream[j] = {sp[todo[j]] - sn[todo[j]] * eps, sn[todo[j]], dist + eps};
      std::vector<RayCaster::Hit>& fwd = sc.fwd;
      fwd.resize(K);
      scene.intersect(stream.data(), fwd.data(), K);
      std::vector<RayCaster::Hit>& bwd_hits = sc.cast_hits;
      bwd_hits.resize(K);
      for (size_t j = 0; j < K; ++j) {
        const float fwd_t = fwd[j].valid() ? fwd[j].t - eps : std::numeric_limits<float>::infinity();
        stream[j] = {sp[todo[j]] + sn[todo[j]] * eps, sn[todo[j]] * -1.f, std::min(dist, std::fabs(fwd_t)) + eps};
      }
      scene.intersect(stream.data(), bwd_hits.data(), K);
      n_rays += 2 * K;
      for (size_t j = 0; j < K; ++j) {
        const RayCaster::Hit bwd = bwd_hits[j];
        const float fwd_t = fwd[j].valid() ? fwd[j].t - eps : std::numeric_limits<float>::infinity();
        const float bwd_t = bwd.valid() ? bwd.t - eps : std::numeric_limits<float>::infinity();
        const uint32_t i = todo[j];
        if (fwd[j].valid() && std::fabs(fwd_t) <= std::fabs(bwd_t)) {
          hits[i] = fwd[j];
          signed_ts[i] = fwd_t;
        } else if (bwd.valid()) {
          hits[i] = bwd;
          signed_ts[i] = -bwd_t;
        }
      }
    }

    for (size_t ct = 0; ct + 1 < texel_start.size(); ++ct) {
        const size_t texel = texel_index[ct];
        const int x = int(texel % W), y = int(texel / W);
        const uint32_t first = texel_start[ct];
        const int k = int(texel_start[ct + 1] - first);
        ++n_covered;
        report.coverage[texel] = 1;
        Accum acc;
        const int side_rays = std::max(1, o.ao_rays / k);
        for (int si = 0; si < k; ++si) {
          const TexelSample& r = list[first + si];
          const uint32_t f = r.face;
          const float w1 = r.w1, w2 = r.w2, w0 = 1.f - w1 - w2;
          const Vec3f nN = interp(low.normal.at(f, 0), low.normal.at(f, 1), low.normal.at(f, 2), w0, w1, w2);
          const RayCaster::Hit& hit = hits[first + si];
          const float signed_t = signed_ts[first + si];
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
                  const RayCaster::Hit th = scene.intersect(org, d, thick_dist);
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
            const Vec3f n = sn[first], p = sp[first];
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
  };
  std::mutex progress_mutex;
  const ChartOverlaps overlaps = for_each_texel_tile(low, W, H, grid, process_tile, [&](size_t done, size_t n) {
    if (progress && (done % 64 == 0 || done == n)) {
      std::lock_guard lock(progress_mutex);
      texforge::report(progress, "baking", double(done) / double(n));
    }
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
  const std::vector<int32_t> sources = gutter_sources(report.coverage, W, H, o.padding);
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
    apply_gutter_sources(out.image, sources);
    report.maps.push_back(std::move(out));
  }
  report.seconds_dilate = seconds_since(t_dilate);
  return report;
}

}  // namespace texforge
