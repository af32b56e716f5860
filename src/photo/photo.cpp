// Photo texturing pipeline: candidates (visibility + quality + mean colour per face and view),
// outlier rejection, view selection, seam levelling, texel sampling, gutters.
#include "photo/photo.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>

#include "core/error.hpp"
#include "photo/photo_impl.hpp"
#include "raycast/raycast.hpp"
#include "topology/topology.hpp"
#include "raster/texels.hpp"

namespace texforge {
namespace photo_impl {

bool sample_linear(const Image& img, Vec2d p, Vec3f& out, const float* lut3) {
  // Pixel centres at (i + 0.5, j + 0.5).
  const double fx = p.x - 0.5, fy = p.y - 0.5;
  if (!(fx >= 0.0 && fy >= 0.0 && fx <= img.width - 1.0 && fy <= img.height - 1.0)) return false;
  const int x0 = std::min(int(fx), img.width - 2 < 0 ? 0 : img.width - 2);
  const int y0 = std::min(int(fy), img.height - 2 < 0 ? 0 : img.height - 2);
  const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
  const float ax = float(fx - x0), ay = float(fy - y0);
  const int ch = img.channels;
  static const auto lut = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = srgb_to_linear(i / 255.f);
    return t;
  }();
  const float* r = lut3 ? lut3 : lut.data();
  const float* g = lut3 ? lut3 + 256 : lut.data();
  const float* b = lut3 ? lut3 + 512 : lut.data();
  auto px = [&](int x, int y) {
    const uint8_t* q = img.row<uint8_t>(y) + size_t(x) * ch;
    return ch >= 3 ? Vec3f{r[q[0]], g[q[1]], b[q[2]]} : Vec3f{r[q[0]], g[q[0]], b[q[0]]};
  };
  out = (px(x0, y0) * (1 - ax) + px(x1, y0) * ax) * (1 - ay) + (px(x0, y1) * (1 - ax) + px(x1, y1) * ax) * ay;
  return true;
}

std::vector<uint32_t> face_adjacency(const Mesh& mesh) {
  const Topology topo = build_topology(mesh);
  std::vector<uint32_t> adj(topo.opposite.size(), kNoFace);
  for (size_t h = 0; h < adj.size(); ++h)
    if (topo.opposite[h] != kNone) adj[h] = topo.opposite[h] / 3;
  return adj;
}

}  // namespace photo_impl

namespace {

using namespace photo_impl;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool finite_camera(const Camera& c) {
  bool ok = std::isfinite(c.fx) && std::isfinite(c.fy) && std::isfinite(c.cx) && std::isfinite(c.cy) && c.fx > 0 &&
            c.fy > 0 && std::isfinite(c.t.x) && std::isfinite(c.t.y) && std::isfinite(c.t.z) &&
            std::isfinite(c.k1) && std::isfinite(c.k2) && std::isfinite(c.p1) && std::isfinite(c.p2) &&
            std::isfinite(c.k3);
  for (double r : c.R) ok = ok && std::isfinite(r);
  return ok;
}

bool mask_ok(const Image& mask, Vec2d p) {
  if (mask.empty()) return true;
  const int x = int(p.x), y = int(p.y);
  if (x < 0 || y < 0 || x >= mask.width || y >= mask.height) return false;
  return mask.row<uint8_t>(y)[size_t(x) * mask.channels] >= 128;
}

void check_photo(const PhotoView& v, const Image& image, const Image& mask) {
  if (image.empty() || image.type != PixelType::u8 || image.channels < 1) throw Error(v.name, "photo is empty or not 8-bit");
  if (image.width != v.camera.width || image.height != v.camera.height)
    throw Error(v.name, "photo is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                            " but its camera is " + std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
  if (!mask.empty() && (mask.width != image.width || mask.height != image.height))
    throw Error(v.name, "mask size differs from the photo's");
}

bool loads_on_demand(const PhotoView& v) { return v.image.empty() && v.load; }

// A view's photo and mask: the caller's, or decoded now through PhotoView::load.
struct Photo {
  Image image, mask;
  bool owned = false;
};
Photo acquire(const PhotoView& v) {
  Photo p;
  if (loads_on_demand(v)) {
    v.load(p.image, p.mask);
    p.owned = true;
  }
  check_photo(v, p.owned ? p.image : v.image, p.owned ? p.mask : v.mask);
  return p;
}
const Image& photo_image(const Photo& p, const PhotoView& v) { return p.owned ? p.image : v.image; }
const Image& photo_mask(const Photo& p, const PhotoView& v) { return p.owned ? p.mask : v.mask; }

// Visibility, quality and mean colour of every face in one view (parallel over faces); appends
// to per_face[f], so candidates stay ordered by view.
void add_view_candidates(const Mesh& mesh, const PhotoView& view, uint32_t v, const Image& image, const Image& mask,
                         const RayCaster& rays, float min_cos, float eps, std::vector<std::vector<Candidate>>& per_face) {
  const size_t F = mesh.triangles.size();
  const Vec3d C = camera_center(view.camera);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, F, 256), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      const Tri& t = mesh.triangles[f];
      const Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
      const Vec3f nrm = cross(b - a, c - a);
      const float len = length(nrm);
      if (!(len > 0.f)) continue;
      const Vec3f n = nrm * (1.f / len);
      const Vec3f centroid = (a + b + c) * (1.f / 3.f);
      const Vec3f to_cam{float(C.x - centroid.x), float(C.y - centroid.y), float(C.z - centroid.z)};
      const float dist = length(to_cam);
      if (!(dist > 0.f) || dot(n, to_cam) / dist < min_cos) continue;
      Vec2d proj[3];
      bool inside = true;
      for (int k = 0; k < 3 && inside; ++k) {
        const auto q = project(view.camera, to_double(mesh.positions[t[k]]));
        inside = q && q->x >= 0.5 && q->y >= 0.5 && q->x <= image.width - 0.5 && q->y <= image.height - 0.5;
        if (inside) proj[k] = *q;
      }
      if (!inside) continue;
      // Test points: the centroid and the corners pulled 10% towards it.
      const Vec3f pts[4] = {centroid, a * 0.9f + centroid * 0.1f, b * 0.9f + centroid * 0.1f, c * 0.9f + centroid * 0.1f};
      bool visible = true;
      for (const Vec3f& p : pts) {
        const auto q = project(view.camera, to_double(p));
        if (!q || !mask_ok(mask, *q)) {
          visible = false;
          break;
        }
        const Vec3f d{float(C.x - p.x), float(C.y - p.y), float(C.z - p.z)};
        const float L = length(d);
        if (rays.occluded(p + n * eps, d * (1.f / L), L - 2.f * eps)) {
          visible = false;
          break;
        }
      }
      if (!visible) continue;
      const double area = 0.5 * std::fabs((proj[1].x - proj[0].x) * (proj[2].y - proj[0].y) -
                                          (proj[2].x - proj[0].x) * (proj[1].y - proj[0].y));
      // Mean colour: a barycentric grid of points over the face (about one per pixel, at most 45).
      const int m = std::clamp(int(std::sqrt(area)), 1, 8);
      Vec3f sum{0, 0, 0};
      int count = 0;
      for (int i = 0; i <= m; ++i)
        for (int j = 0; j <= m - i; ++j) {
          const float w1 = (i + 1.f / 3.f) / (m + 1.f), w2 = (j + 1.f / 3.f) / (m + 1.f);
          const Vec3f p = a * (1.f - w1 - w2) + b * w1 + c * w2;
          const auto q = project(view.camera, to_double(p));
          Vec3f col;
          if (q && sample_linear(image, *q, col)) sum = sum + col, ++count;
        }
      if (count == 0) continue;
      per_face[f].push_back({v, float(area), sum * (1.f / float(count))});
    }
  });
}

// Candidates over every view, one photo at a time; the next photo is decoded while this one is
// used, so at most two are held.
Candidates find_candidates(const Mesh& mesh, const std::vector<PhotoView>& views, const RayCaster& rays, float min_cos,
                           float eps, const ProgressCallback& progress) {
  const size_t F = mesh.triangles.size(), V = views.size();
  std::vector<std::vector<Candidate>> per_face(F);
  Photo cur = acquire(views[0]);
  for (size_t v = 0; v < V; ++v) {
    Photo next;
    tbb::task_group loader;
    if (v + 1 < V) loader.run([&] { next = acquire(views[v + 1]); });
    try {
      add_view_candidates(mesh, views[v], uint32_t(v), photo_image(cur, views[v]), photo_mask(cur, views[v]), rays, min_cos,
                          eps, per_face);
    } catch (...) {
      try {
        loader.wait();
      } catch (...) {
      }
      throw;
    }
    loader.wait();  // rethrows the loader's error
    cur = std::move(next);
    texforge::report(progress, "visibility", double(v + 1) / double(V));
  }
  Candidates c;
  c.start.resize(F + 1, 0);
  for (size_t f = 0; f < F; ++f) c.start[f + 1] = c.start[f] + uint32_t(per_face[f].size());
  c.list.reserve(c.start[F]);
  for (auto& l : per_face) c.list.insert(c.list.end(), l.begin(), l.end());
  return c;
}

// What texturing reads of each view once the labels are known: the caller's photo as it is, or,
// for photos loaded on demand, the crop covering the projections of the view's faces (their
// corners, plus edge midpoints under lens distortion, which bends edges), with a margin for the
// bilinear and 3x3 levelling reads. Decoded again, in parallel over views.
std::vector<ViewPixels> view_pixels(const Mesh& mesh, const std::vector<PhotoView>& views, const std::vector<uint32_t>& label,
                                    const std::vector<ColorCorrection>& exposure) {
  const size_t V = views.size();
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::vector<std::array<double, 4>> box(V, {inf, inf, -inf, -inf});
  auto grow = [&](size_t v, Vec3f p) {
    if (const auto q = project(views[v].camera, to_double(p))) {
      auto& b = box[v];
      b[0] = std::min(b[0], q->x), b[1] = std::min(b[1], q->y), b[2] = std::max(b[2], q->x), b[3] = std::max(b[3], q->y);
    }
  };
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (label[f] == 0 || !loads_on_demand(views[label[f] - 1])) continue;
    const size_t v = label[f] - 1;
    const Camera& cam = views[v].camera;
    const bool distorted = cam.k1 != 0 || cam.k2 != 0 || cam.k3 != 0 || cam.p1 != 0 || cam.p2 != 0;
    const Tri& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      grow(v, mesh.positions[t[k]]);
      if (distorted) grow(v, (mesh.positions[t[k]] + mesh.positions[t[(k + 1) % 3]]) * 0.5f);
    }
  }
  std::vector<ViewPixels> px(V);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, V, 1), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t v = r.begin(); v != r.end(); ++v) {
      if (!exposure.empty()) {
        px[v].lut.resize(3 * 256);
        for (int c = 0; c < 3; ++c)
          for (int i = 0; i < 256; ++i)
            px[v].lut[size_t(c) * 256 + size_t(i)] = srgb_to_linear(std::clamp(exposure[v].apply(float(i) / 255.f, c), 0.f, 1.f));
      }
      if (!loads_on_demand(views[v])) {
        px[v].external = &views[v].image;
        continue;
      }
      if (!(box[v][0] <= box[v][2])) continue;  // no face uses this view
      Photo p = acquire(views[v]);
      const Image& img = p.image;
      const double margin = 4.0 + 0.01 * std::max(box[v][2] - box[v][0], box[v][3] - box[v][1]);
      const int x0 = std::clamp(int(std::floor(box[v][0] - margin)), 0, img.width);
      const int y0 = std::clamp(int(std::floor(box[v][1] - margin)), 0, img.height);
      const int x1 = std::clamp(int(std::ceil(box[v][2] + margin)), x0, img.width);
      const int y1 = std::clamp(int(std::ceil(box[v][3] + margin)), y0, img.height);
      if (x0 == 0 && y0 == 0 && x1 == img.width && y1 == img.height) {
        px[v].owned = std::move(p.image);
        continue;
      }
      Image crop = make_image(x1 - x0, y1 - y0, img.channels, img.type, img.color_space);
      const size_t bpp = size_t(img.channels);
      for (int y = y0; y < y1; ++y) std::memcpy(crop.row<uint8_t>(y - y0), img.row<uint8_t>(y) + size_t(x0) * bpp, crop.row_bytes());
      px[v].owned = std::move(crop);
      px[v].offset_x = x0, px[v].offset_y = y0;
    }
  });
  return px;
}

}  // namespace

Image texture_from_photos(const Mesh& mesh, const std::vector<PhotoView>& views, const PhotoTextureOptions& o,
                          PhotoTextureReport* out_report, const ProgressCallback& progress) {
  if (mesh.triangles.empty()) throw Error("texture: the mesh has no triangles");
  if (mesh.uv.empty()) throw Error("texture: the mesh has no UVs (unwrap it first)");
  if (views.empty()) throw Error("texture: no photos");
  if (o.resolution < 1 || o.resolution > 32768) throw Error("texture: resolution must be 1..32768");
  const int grid = int(std::lround(std::sqrt(double(std::max(o.samples, 1)))));
  if (grid * grid != o.samples || grid > 8) throw Error("texture: samples must be a square number from 1 to 64");
  for (const PhotoView& v : views) {
    if (!loads_on_demand(v)) check_photo(v, v.image, v.mask);  // the others are checked as they load
    if (!finite_camera(v.camera)) throw Error(v.name, "camera has a non-finite or non-positive parameter");
  }
  PhotoTextureReport report;
  const size_t F = mesh.triangles.size();
  report.faces = uint32_t(F);

  auto t0 = Clock::now();
  const Bounds bb = bounds(mesh);
  const float eps = 1e-4f * length(bb.max - bb.min);
  const RayCaster rays(mesh);
  texforge::report(progress, "visibility", 0.0);
  Candidates cand = find_candidates(mesh, views, rays, o.min_cos, eps, progress);
  report.seconds_visibility = seconds_since(t0);
  if (cand.list.empty()) throw Error("texture: no face is visible in any photo (check the cameras and the mesh's frame)");

  t0 = Clock::now();
  texforge::report(progress, "view selection", 0.0);
  std::vector<ColorCorrection> exposure;
  if (o.normalize_exposure && views.size() > 1) {
    exposure = estimate_exposure(cand, views.size());
    apply_exposure(cand, exposure);
  }
  if (o.outlier_rejection) report.rejected_candidates = reject_outliers(cand);
  const std::vector<uint32_t> adj = face_adjacency(mesh);
  const Labeling lab = o.selection == ViewSelection::mrf ? select_views_mrf(cand, adj, o.smoothness)
                                                         : select_views_angle(mesh, views, cand, adj, o.border_threshold);
  report.energy_initial = lab.energy_initial, report.energy_final = lab.energy_final;
  report.faces_per_view.assign(views.size(), 0);
  report.face_view = lab.label;
  for (size_t f = 0; f < F; ++f) {
    if (lab.label[f] == 0) ++report.faces_unseen;
    else ++report.faces_per_view[lab.label[f] - 1];
    for (int k = 0; k < 3; ++k)
      if (adj[3 * f + k] != kNoFace && adj[3 * f + k] > f && lab.label[adj[3 * f + k]] != lab.label[f]) ++report.seam_edges;
  }
  for (size_t f = 0; f < F; ++f) {
    const double a = triangle_area(mesh, f);
    report.area += a;
    if (lab.label[f] == 0) report.area_unseen += a;
  }
  // Colours for the unseen faces' texels (linear RGB per vertex), unless the atlas fill is asked for.
  std::vector<Vec3f> fill_vertex;
  if (o.unseen_fill == UnseenFill::surface && report.faces_unseen > 0) fill_vertex = unseen_vertex_colors(mesh, lab.label, cand);
  const Vec3f fill_linear{srgb_to_linear(std::clamp(o.fill_color.x, 0.f, 1.f)), srgb_to_linear(std::clamp(o.fill_color.y, 0.f, 1.f)),
                          srgb_to_linear(std::clamp(o.fill_color.z, 0.f, 1.f))};
  report.seconds_selection = seconds_since(t0);

  t0 = Clock::now();
  texforge::report(progress, "seam levelling", 0.0);
  std::vector<ViewPixels> pixels = view_pixels(mesh, views, lab.label, exposure);
  Leveling lev;
  if (o.level_seams) lev = level_seams(mesh, views, pixels, lab.label, adj);
  report.seconds_leveling = seconds_since(t0);

  // Seam edges for local blending: per face edge, the texel-space height of the face over that
  // edge when the face across it has another view (0 otherwise).
  const int R = o.resolution;
  const int blend_width = o.seam_blend < 0 ? std::max(2, R / 512) : o.seam_blend;
  const bool blend = blend_width > 0 && views.size() < 0x7fff;
  std::vector<float> seam_height;
  if (blend) {
    seam_height.assign(3 * F, 0.f);
    for (size_t f = 0; f < F; ++f) {
      if (lab.label[f] == 0) continue;
      Vec2f P[3];
      for (int k = 0; k < 3; ++k) {
        const Vec2f uv = mesh.uv.at(f, k);
        P[k] = {uv.x * float(R), (1.f - uv.y) * float(R)};
      }
      const float area2 = std::fabs((P[1].x - P[0].x) * (P[2].y - P[0].y) - (P[2].x - P[0].x) * (P[1].y - P[0].y));
      for (int k = 0; k < 3; ++k) {
        const uint32_t g = adj[3 * f + k];
        if (g == kNoFace || lab.label[g] == 0 || lab.label[g] == lab.label[f]) continue;
        const Vec2f e = P[(k + 1) % 3] - P[k];
        const float len = std::sqrt(e.x * e.x + e.y * e.y);
        if (len > 0.f) seam_height[3 * f + k] = area2 / len;
      }
    }
  }
  // The offset of (vertex, label of face g) for local blending: g's corner at that vertex.
  auto corner_offset = [&](uint32_t g, uint32_t vertex) {
    for (int c = 0; c < 3; ++c)
      if (mesh.triangles[g][c] == vertex && !lev.offsets.empty() && lev.offset_index[3 * g + c] >= 0)
        return lev.offsets[lev.offset_index[3 * g + c]];
    return Vec3f{0, 0, 0};
  };

  // Texels: each sample from its face's photo, plus the interpolated offset; averaged per texel.
  t0 = Clock::now();
  Image tex = make_image(R, R, 3, PixelType::u8, ColorSpace::srgb);
  std::vector<uint16_t> patch(size_t(R) * R, 0);  // per texel: its view + 1 (0: no colour)
  std::vector<uint8_t> filled(o.unseen_fill == UnseenFill::atlas ? 0 : size_t(R) * R, 0);  // unseen texels given a fill
  std::vector<SeamTexel> seam_texels;
  std::atomic<uint64_t> texels{0}, unseen{0};
  std::mutex progress_mutex, seam_mutex;
  for_each_texel_tile(
      mesh, R, R, grid,
      [&](const TexelTile& tile) {
        uint64_t n_tex = 0, n_unseen = 0;
        std::vector<SeamTexel> local_seams;
        for (size_t i = 0; i < tile.texel.size(); ++i) {
          Vec3f sum{0, 0, 0};
          int count = 0;
          const TexelSample* first = nullptr;
          Vec3f first_p{0, 0, 0};
          for (uint32_t s = tile.start[i]; s < tile.start[i + 1]; ++s) {
            const TexelSample& smp = tile.samples[s];
            const uint32_t l = lab.label[smp.face];
            if (l == 0) continue;
            const float w0 = 1.f - smp.w1 - smp.w2;
            const Tri& t = mesh.triangles[smp.face];
            const Vec3f p = mesh.positions[t[0]] * w0 + mesh.positions[t[1]] * smp.w1 + mesh.positions[t[2]] * smp.w2;
            const auto q = project(views[l - 1].camera, to_double(p));
            Vec3f col;
            if (!q || !sample_view(pixels[l - 1], *q, col)) continue;
            if (!lev.offsets.empty()) {
              const float w[3] = {w0, smp.w1, smp.w2};
              for (int k = 0; k < 3; ++k) {
                const int32_t oi = lev.offset_index[3 * smp.face + k];
                if (oi >= 0) col = col + lev.offsets[oi] * w[k];
              }
            }
            if (!first) first = &smp, first_p = p;
            sum = sum + col, ++count;
          }
          ++n_tex;
          const uint32_t texel = tile.texel[i];
          uint8_t* dst = tex.data.data() + size_t(texel) * 3;
          if (count == 0) {
            ++n_unseen;
            if (o.unseen_fill == UnseenFill::atlas) continue;
            Vec3f c = fill_linear;
            if (!fill_vertex.empty()) {
              c = {0, 0, 0};
              for (uint32_t s = tile.start[i]; s < tile.start[i + 1]; ++s) {
                const TexelSample& smp = tile.samples[s];
                const Tri& t = mesh.triangles[smp.face];
                c = c + fill_vertex[t[0]] * (1.f - smp.w1 - smp.w2) + fill_vertex[t[1]] * smp.w1 + fill_vertex[t[2]] * smp.w2;
              }
              c = c * (1.f / float(tile.start[i + 1] - tile.start[i]));
            }
            for (int k = 0; k < 3; ++k) dst[k] = uint8_t(std::lround(255.f * linear_to_srgb(std::clamp(c[k], 0.f, 1.f))));
            filled[texel] = 1;
            continue;
          }
          const Vec3f c = sum * (1.f / float(count));
          dst[0] = uint8_t(std::lround(255.f * linear_to_srgb(std::clamp(c.x, 0.f, 1.f))));
          dst[1] = uint8_t(std::lround(255.f * linear_to_srgb(std::clamp(c.y, 0.f, 1.f))));
          dst[2] = uint8_t(std::lround(255.f * linear_to_srgb(std::clamp(c.z, 0.f, 1.f))));
          const uint32_t f = first->face;
          patch[texel] = blend ? uint16_t(lab.label[f]) : uint16_t(1);
          if (!blend) continue;
          // A seam texel: within one texel of an edge to another view's face. Its correction is
          // half the jump to that view's (levelled) colour at the same surface point.
          const float w[3] = {1.f - first->w1 - first->w2, first->w1, first->w2};
          int best = -1;
          float best_d = 1.f;
          for (int k = 0; k < 3; ++k) {
            const float h = seam_height[3 * f + k];
            if (h > 0.f && w[(k + 2) % 3] * h <= best_d) best = k, best_d = w[(k + 2) % 3] * h;
          }
          if (best < 0) continue;
          const uint32_t g = adj[3 * f + size_t(best)], lg = lab.label[g];
          const auto q = project(views[lg - 1].camera, to_double(first_p));
          Vec3f other;
          if (!q || !sample_view(pixels[lg - 1], *q, other)) continue;
          const Tri& t = mesh.triangles[f];
          const float wa = w[best] + w[(best + 1) % 3] > 0.f ? w[best] / (w[best] + w[(best + 1) % 3]) : 0.5f;
          other = other + corner_offset(g, t[size_t(best)]) * wa + corner_offset(g, t[size_t(best + 1) % 3]) * (1.f - wa);
          constexpr float kMaxDelta = 0.2f;  // linear RGB: larger jumps are not exposure, do not smear them
          const Vec3f d = (other - c) * 0.5f;
          local_seams.push_back({texel, {std::clamp(d.x, -kMaxDelta, kMaxDelta), std::clamp(d.y, -kMaxDelta, kMaxDelta),
                                         std::clamp(d.z, -kMaxDelta, kMaxDelta)}});
        }
        texels += n_tex, unseen += n_unseen;
        if (!local_seams.empty()) {
          std::lock_guard lock(seam_mutex);
          seam_texels.insert(seam_texels.end(), local_seams.begin(), local_seams.end());
        }
      },
      [&](size_t done, size_t n) {
        if (progress && (done % 64 == 0 || done == n)) {
          std::lock_guard lock(progress_mutex);
          texforge::report(progress, "texture", double(done) / double(n));
        }
      });
  report.seconds_texture = seconds_since(t0);
  pixels = {};  // the photos' crops are read no more: free them before the blending solve
  t0 = Clock::now();
  if (blend) report.texels_blended = blend_seams(tex, patch, std::move(seam_texels), blend_width);
  report.seconds_blending = seconds_since(t0);
  t0 = Clock::now();
  std::vector<uint8_t> seen(patch.size());
  for (size_t i = 0; i < patch.size(); ++i) seen[i] = patch[i] != 0 || (!filled.empty() && filled[i]);
  patch = {};
  report.texels = texels, report.texels_unseen = unseen;
  // The gutters (and with UnseenFill::atlas the unseen texels) take the nearest seen texel's colour.
  dilate_gutters(tex, seen, o.padding);
  report.seconds_texture += seconds_since(t0);
  if (report.faces_unseen > 0)
    report.warnings.push_back(std::to_string(report.faces_unseen) + " of " + std::to_string(F) +
                              " faces are seen by no photo: filled " +
                              (o.unseen_fill == UnseenFill::atlas     ? std::string("from their neighbours in the atlas")
                               : o.unseen_fill == UnseenFill::surface ? std::string("with the nearest seen colour along the surface")
                                                                      : std::string("with the fill colour")));
  if (out_report) *out_report = std::move(report);
  return tex;
}

}  // namespace texforge
