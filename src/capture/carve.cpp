// refine_hull: photo-consistency carving of the visual hull's grid (capture.hpp).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "capture/capture.hpp"
#include "capture/grid.hpp"
#include "core/error.hpp"

namespace texforge {

using namespace capture_impl;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One photo with what the consistency test needs of it.
struct ColorView {
  const Camera* cam = nullptr;
  const Image* photo = nullptr;
  bool pinhole = true;
  Vec3d centre{};
  double focal = 1;
  cv::Mat dist_in;          // per pixel: distance to the nearest pixel outside the silhouette
  double noise = 1;         // image noise, sRGB 0..255
  std::array<double, 3> gain{1, 1, 1};
  std::vector<float> zbuf;  // nearest surface-voxel depth per pixel
  std::vector<float> zback; // farthest

  // Pixel position and camera depth of a world point; false behind the camera.
  bool project(const Vec3d& p, double& u, double& v, double& z) const {
    const Camera& c = *cam;
    z = c.R[6] * p.x + c.R[7] * p.y + c.R[8] * p.z + c.t.z;
    if (!(z > 0)) return false;
    if (pinhole) {
      const double x = c.R[0] * p.x + c.R[1] * p.y + c.R[2] * p.z + c.t.x, y = c.R[3] * p.x + c.R[4] * p.y + c.R[5] * p.z + c.t.y;
      u = c.fx * x / z + c.cx, v = c.fy * y / z + c.cy;
      return true;
    }
    const auto px = texforge::project(c, p);
    if (!px) return false;
    u = px->x, v = px->y;
    return true;
  }
};

// Image noise (sRGB 0..255): Immerkaer's estimator made robust, 1.4826 x the median of |L * N|
// over the pixels whose 3x3 window lies inside the silhouette, / 6, with L the luminance and N the
// difference of two Laplacians [1 -2 1; -2 4 -2; 1 -2 1] (blind to flat and linear shading, so
// texture weighs far less than in plain neighbour differences); at least 1 (quantisation, JPEG).
double image_noise(const Image& photo, const Image& mask) {
  std::vector<float> d;
  const int ch = photo.channels;
  auto lum = [&](int x, int y) {
    const uint8_t* p = photo.row<uint8_t>(y) + ch * x;
    return 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2];
  };
  for (int y = 1; y + 1 < photo.height; y += 2)
    for (int x = 1; x + 1 < photo.width; ++x) {
      bool in = true;
      for (int dy = -1; dy <= 1 && in; ++dy)
        for (int dx = -1; dx <= 1; ++dx) in = in && mask.row<uint8_t>(y + dy)[x + dx] >= 128;
      if (!in) continue;
      const float v = lum(x - 1, y - 1) - 2 * lum(x, y - 1) + lum(x + 1, y - 1) - 2 * lum(x - 1, y) + 4 * lum(x, y) -
                      2 * lum(x + 1, y) + lum(x - 1, y + 1) - 2 * lum(x, y + 1) + lum(x + 1, y + 1);
      d.push_back(std::abs(v));
    }
  if (d.empty()) return 1;
  std::nth_element(d.begin(), d.begin() + ptrdiff_t(d.size() / 2), d.end());
  return std::max(1.0, 1.4826 * d[d.size() / 2] / 6);
}

// The 14 neighbours of a grid point in the Kuhn split (the edges along the 7 directions of
// {0,1}^3 \ 0, both ways), and which pairs of them are joined in its link: a and b are, when b - a
// is itself one of the 14 (the triangulation is a flag complex).
struct KuhnLink {
  int off[14][3];
  uint16_t adj[14];
  std::vector<uint8_t> connected;  // per 14-bit mask: non-empty and connected in the link

  KuhnLink() {
    int n = 0;
    for (int d = 1; d < 8; ++d)
      for (int s : {1, -1}) off[n][0] = s * (d & 1), off[n][1] = s * ((d >> 1) & 1), off[n][2] = s * ((d >> 2) & 1), ++n;
    for (int a = 0; a < 14; ++a) {
      adj[a] = 0;
      for (int b = 0; b < 14; ++b) {
        const int dx = off[b][0] - off[a][0], dy = off[b][1] - off[a][1], dz = off[b][2] - off[a][2];
        const bool same_sign = (dx >= 0 && dy >= 0 && dz >= 0) || (dx <= 0 && dy <= 0 && dz <= 0);
        if (a != b && same_sign && std::abs(dx) <= 1 && std::abs(dy) <= 1 && std::abs(dz) <= 1) adj[a] |= uint16_t(1u << b);
      }
    }
    connected.assign(1u << 14, 0);
    for (uint32_t m = 1; m < (1u << 14); ++m) {
      uint32_t seen = m & (~m + 1), frontier = seen;
      while (frontier) {
        uint32_t next = 0;
        for (uint32_t f = frontier; f; f &= f - 1) next |= adj[std::countr_zero(f)];
        next &= m & ~seen;
        seen |= next, frontier = next;
      }
      connected[m] = seen == m;
    }
  }
};

const KuhnLink& kuhn_link() {
  static const KuhnLink link;
  return link;
}

// Can the inside point v become outside without changing the topology of the inside set (and of
// the outside) on the Kuhn triangulation? Its link is a 2-sphere: yes when the inside part and
// the outside part of the link are both non-empty and connected.
bool simple_point(const LabelGrid& g, size_t v, const KuhnLink& L) {
  const ptrdiff_t sx = 1, sy = ptrdiff_t(g.px()), sz = ptrdiff_t(g.px() * g.py());
  uint32_t in = 0;
  for (int a = 0; a < 14; ++a) {
    const ptrdiff_t d = L.off[a][0] * sx + L.off[a][1] * sy + L.off[a][2] * sz;
    if (g.label[size_t(ptrdiff_t(v) + d)] == kInside) in |= 1u << a;
  }
  const uint32_t out = ~in & 0x3fffu;
  return L.connected[in] && L.connected[out];
}

struct Sample {
  uint16_t view;
  float rgb[3];
  float tol;  // the colour difference this view tolerates
};

}  // namespace

CarveOptions carve_preset(const std::string& name) {
  CarveOptions o;
  if (name == "none") {
    o.max_iterations = 0;
  } else if (name == "fast") {
    o.max_iterations = 16;
    o.max_window = 2;
  } else if (name != "quality") {
    throw Error("--carve: '" + name + "' is not one of none, fast, quality");
  }
  return o;
}

Mesh refine_hull(const std::vector<SilhouetteView>& sviews, const std::vector<const Image*>& photos, const HullOptions& ho,
                 const CarveOptions& co_in, HullReport* hull_out, CarveReport* carve_out, const ProgressCallback& progress) {
  if (photos.size() != sviews.size())
    throw Error("refine hull: " + std::to_string(photos.size()) + " photos for " + std::to_string(sviews.size()) + " views");
  for (size_t i = 0; i < photos.size(); ++i) {
    const Image* p = photos[i];
    if (!p || p->empty() || p->type != PixelType::u8 || (p->channels != 3 && p->channels != 4))
      throw Error("refine hull: view " + std::to_string(i) + ": the photo must be 8-bit RGB or RGBA");
    if (p->width != sviews[i].camera.width || p->height != sviews[i].camera.height)
      throw Error("refine hull: view " + std::to_string(i) + ": photo is " + std::to_string(p->width) + "x" +
                  std::to_string(p->height) + " but its camera is " + std::to_string(sviews[i].camera.width) + "x" +
                  std::to_string(sviews[i].camera.height));
  }
  const CarveOptions& co = co_in;
  HullReport hr;
  CarveReport cr;
  HullGrid h = hull_grid(sviews, ho, hr, progress);
  LabelGrid& g = h.grid;
  const auto t0 = Clock::now();
  cr.inside_before = hr.inside_points;
  const double cell_volume = g.voxel * g.voxel * g.voxel;
  cr.volume_before = double(cr.inside_before) * cell_volume;

  const size_t nv = sviews.size();
  std::vector<ColorView> views(co.max_iterations > 0 ? nv : 0);
  tbb::parallel_for(size_t(0), views.size(), [&](size_t i) {
    ColorView& v = views[i];
    const Camera& c = sviews[i].camera;
    v.cam = &c;
    v.photo = photos[i];
    v.pinhole = c.k1 == 0 && c.k2 == 0 && c.k3 == 0 && c.p1 == 0 && c.p2 == 0;
    v.centre = camera_center(c);
    v.focal = 0.5 * (std::abs(c.fx) + std::abs(c.fy));
    cv::Mat m(sviews[i].mask.height, sviews[i].mask.width, CV_8U, const_cast<uint8_t*>(sviews[i].mask.data.data()),
              sviews[i].mask.row_bytes());
    cv::Mat obj;
    cv::threshold(m, obj, 127, 255, cv::THRESH_BINARY);
    cv::distanceTransform(obj, v.dist_in, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    v.noise = image_noise(*photos[i], sviews[i].mask);
  });
  for (const ColorView& v : views) cr.noise += v.noise / double(nv);

  const KuhnLink& link = kuhn_link();
  const ptrdiff_t sx = 1, sy = ptrdiff_t(g.px()), sz = ptrdiff_t(g.px() * g.py());
  const ptrdiff_t six[6] = {sx, -sx, sy, -sy, sz, -sz};
  const int wmin = std::max(0, co.window), wmax = std::max(wmin, co.max_window);
  const int min_views = std::max(1, co.min_views);
  std::vector<uint64_t> surface;
  std::vector<Vec3d> normal;
  std::vector<float> ratio;    // spread / threshold per surface voxel (0 when not tested)
  std::vector<uint16_t> seen;  // views that see it
  bool gains_done = false;

  // The colours of the views that see surface voxel s (visibility from the current z-buffers).
  // The colours of the views that see surface voxel s (visibility from the current z-buffers).
  // Returns false for a rim voxel: one that some view sees within a voxel of its silhouette's
  // border (it makes that silhouette, which the carving must keep).
  auto samples_of = [&](size_t s, std::vector<Sample>& out) {
    out.clear();
    const size_t v = size_t(surface[s]);
    const size_t i = v % g.px(), j = (v / g.px()) % g.py(), k = v / (g.px() * g.py());
    const Vec3d p = g.point(double(i), double(j), double(k));
    bool rim = false;
    for (size_t vi = 0; vi < views.size(); ++vi) {
      const ColorView& cv = views[vi];
      double u, w, z;
      if (!cv.project(p, u, w, z)) continue;
      const Image& im = *cv.photo;
      const int x = int(std::floor(u)), y = int(std::floor(w));
      if (x < 0 || y < 0 || x >= im.width || y >= im.height) continue;
      if (cv.zbuf[size_t(y) * size_t(im.width) + size_t(x)] < float(z - 2 * g.voxel)) continue;  // occluded (2 voxels: the staircase of a slanted surface)
      const double spacing = g.voxel * cv.focal / z;  // projected voxel, pixels
      const float inner = cv.dist_in.at<float>(y, x);
      // Near the border, and the solid is thin along the ray: carving it would shrink the silhouette.
      const size_t at = size_t(y) * size_t(im.width) + size_t(x);
      if (inner <= std::max(1.5, spacing) && cv.zback[at] - cv.zbuf[at] < float(3 * g.voxel)) rim = true;
      const Vec3d to_cam = cv.centre - p;
      const double dist = length(to_cam);
      if (!(dot(normal[s], to_cam) > co.min_cos * dist)) continue;
      const int r = std::clamp(int(std::lround(0.5 * spacing)), wmin, wmax);
      if (x - r < 0 || y - r < 0 || x + r >= im.width || y + r >= im.height) continue;
      if (!(inner > r + 1.0f)) continue;  // the window leaves the silhouette
      double sum[3] = {0, 0, 0}, left[3] = {0, 0, 0}, right[3] = {0, 0, 0}, top[3] = {0, 0, 0}, bottom[3] = {0, 0, 0};
      const int ch = im.channels;
      for (int yy = y - r; yy <= y + r; ++yy) {
        const uint8_t* row = im.row<uint8_t>(yy);
        for (int xx = x - r; xx <= x + r; ++xx)
          for (int c = 0; c < 3; ++c) {
            const double val = row[ch * xx + c];
            sum[c] += val;
            if (xx == x - r) left[c] += val;
            if (xx == x + r) right[c] += val;
            if (yy == y - r) top[c] += val;
            if (yy == y + r) bottom[c] += val;
          }
      }
      const double n = double((2 * r + 1) * (2 * r + 1)), edge = double((2 * r + 1) * 2 * r);
      Sample smp;
      smp.view = uint16_t(vi);
      double g2 = 0;
      for (int c = 0; c < 3; ++c) {
        smp.rgb[c] = float(sum[c] / n / cv.gain[size_t(c)]);
        const double gx = (right[c] - left[c]) / edge, gy = (bottom[c] - top[c]) / edge;
        g2 += gx * gx + gy * gy;
      }
      // The colour change the view can see from the grid's offset to the true surface (half a
      // voxel along the normal slides the hit point by tan(angle) x that along the surface).
      const double cos_a = std::min(1.0, dot(normal[s], to_cam) / dist);
      const double tan_a = std::sqrt(std::max(0.0, 1 - cos_a * cos_a)) / cos_a;
      smp.tol = float(co.noise_factor * cv.noise + co.texture_factor * std::sqrt(g2) * (g.voxel * cv.focal / z) * (0.5 + tan_a));
      out.push_back(smp);
    }
    return !rim;
  };
  auto median3 = [](const std::vector<Sample>& ss, float m[3]) {
    std::vector<float> t(ss.size());
    for (int c = 0; c < 3; ++c) {
      for (size_t a = 0; a < ss.size(); ++a) t[a] = ss[a].rgb[c];
      std::nth_element(t.begin(), t.begin() + ptrdiff_t(t.size() / 2), t.end());
      float med = t[t.size() / 2];
      if (t.size() % 2 == 0) med = 0.5f * (med + *std::max_element(t.begin(), t.begin() + ptrdiff_t(t.size() / 2)));
      m[c] = med;
    }
  };

  int it = 0;
  for (; it < co.max_iterations; ++it) {
    report(progress, "refine", double(it) / co.max_iterations);
    // 1. Surface voxels, in index order, and their normals.
    std::vector<std::vector<uint64_t>> slabs(g.pz());
    tbb::parallel_for(size_t(1), g.pz() - 1, [&](size_t k) {
      for (size_t j = 1; j + 1 < g.py(); ++j)
        for (size_t i = 1; i + 1 < g.px(); ++i) {
          const size_t v = g.index(i, j, k);
          if (g.label[v] != kInside) continue;
          for (ptrdiff_t d : six)
            if (g.label[size_t(ptrdiff_t(v) + d)] != kInside) {
              slabs[k].push_back(v);
              break;
            }
        }
    });
    surface.clear();
    for (auto& s : slabs) surface.insert(surface.end(), s.begin(), s.end());
    const size_t ns = surface.size();
    normal.assign(ns, Vec3d{});
    tbb::parallel_for(size_t(0), ns, [&](size_t s) {
      const size_t v = size_t(surface[s]);
      const int i = int(v % g.px()), j = int((v / g.px()) % g.py()), k = int(v / (g.px() * g.py()));
      Vec3d n{};
      for (int dz = -2; dz <= 2; ++dz)
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            if (dx * dx + dy * dy + dz * dz > 6) continue;
            const int a = i + dx, b = j + dy, c = k + dz;
            const bool outside = a < 0 || b < 0 || c < 0 || a >= int(g.px()) || b >= int(g.py()) || c >= int(g.pz()) ||
                                 g.label[g.index(size_t(a), size_t(b), size_t(c))] != kInside;
            if (outside) n = n + Vec3d{double(dx), double(dy), double(dz)};
          }
      const double len = length(n);
      normal[s] = len > 0 ? n * (1 / len) : Vec3d{};
    });

    // 2. Per view, the z-buffer of the splatted surface voxels.
    tbb::parallel_for(size_t(0), views.size(), [&](size_t vi) {
      ColorView& cv = views[vi];
      const int W = cv.photo->width, H = cv.photo->height;
      cv.zbuf.assign(size_t(W) * size_t(H), std::numeric_limits<float>::infinity());
      cv.zback.assign(size_t(W) * size_t(H), -std::numeric_limits<float>::infinity());
      for (size_t s = 0; s < ns; ++s) {
        const size_t v = size_t(surface[s]);
        const Vec3d p = g.point(double(v % g.px()), double((v / g.px()) % g.py()), double(v / (g.px() * g.py())));
        double u, w, z;
        if (!cv.project(p, u, w, z)) continue;
        const double r = std::max(0.71, 0.71 * g.voxel * cv.focal / z);
        const int x0 = std::max(0, int(std::floor(u - r))), x1 = std::min(W - 1, int(std::floor(u + r)));
        const int y0 = std::max(0, int(std::floor(w - r))), y1 = std::min(H - 1, int(std::floor(w + r)));
        const float zf = float(z);
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x) {
            const double du = x + 0.5 - u, dv = y + 0.5 - w;
            if (du * du + dv * dv > r * r) continue;
            float& d = cv.zbuf[size_t(y) * size_t(W) + size_t(x)];
            d = std::min(d, zf);
            float& b = cv.zback[size_t(y) * size_t(W) + size_t(x)];
            b = std::max(b, zf);
          }
      }
    });

    // Exposure gains, once: per view and channel, the median of its colour over the voxel's median.
    if (!gains_done) {
      gains_done = true;
      std::vector<std::vector<std::array<float, 3>>> per(views.size());
      std::vector<std::vector<std::pair<uint16_t, std::array<float, 3>>>> found(ns);
      tbb::parallel_for(size_t(0), ns, [&](size_t s) {
        thread_local std::vector<Sample> ss;
        if (!samples_of(s, ss) || ss.size() < 2) return;
        float m[3];
        median3(ss, m);
        if (m[0] < 8 || m[1] < 8 || m[2] < 8) return;
        for (const Sample& x : ss) found[s].push_back({x.view, {x.rgb[0] / m[0], x.rgb[1] / m[1], x.rgb[2] / m[2]}});
      });
      for (const auto& f : found)
        for (const auto& [vi, q] : f) per[vi].push_back(q);
      for (size_t vi = 0; vi < views.size(); ++vi) {
        if (per[vi].size() < 50) continue;
        for (int c = 0; c < 3; ++c) {
          std::vector<float> t(per[vi].size());
          for (size_t a = 0; a < t.size(); ++a) t[a] = per[vi][a][size_t(c)];
          std::nth_element(t.begin(), t.begin() + ptrdiff_t(t.size() / 2), t.end());
          views[vi].gain[size_t(c)] = std::clamp(double(t[t.size() / 2]), 0.5, 2.0);
        }
      }
    }

    // 3. The consistency test.
    ratio.assign(ns, 0.f);
    std::vector<uint8_t> rims(ns, 0);
    seen.assign(ns, 0);
    tbb::parallel_for(size_t(0), ns, [&](size_t s) {
      thread_local std::vector<Sample> ss;
      thread_local std::vector<float> d;
      const bool carvable = samples_of(s, ss);
      seen[s] = uint16_t(ss.size());
      if (!carvable) {
        rims[s] = 1;
        return;
      }
      if (int(ss.size()) < min_views) return;
      float m[3];
      median3(ss, m);
      d.resize(ss.size());
      for (size_t a = 0; a < ss.size(); ++a) {
        const float e0 = ss[a].rgb[0] - m[0], e1 = ss[a].rgb[1] - m[1], e2 = ss[a].rgb[2] - m[2];
        d[a] = std::sqrt(e0 * e0 + e1 * e1 + e2 * e2) / std::max(ss[a].tol, 1e-3f);
      }
      const size_t rank = std::min(ss.size() - 1, size_t(std::max(0.0, std::ceil(co.robust_fraction * double(ss.size())) - 1)));
      std::nth_element(d.begin(), d.begin() + ptrdiff_t(rank), d.end());
      ratio[s] = d[rank];
    });

    // 4. Carve the inconsistent simple points, the most inconsistent first.
    std::vector<uint32_t> cand;
    cr.unseen = 0;
    cr.rim = 0;
    for (size_t s = 0; s < ns; ++s) {
      if (rims[s]) ++cr.rim;
      else if (seen[s] < min_views) ++cr.unseen;
      else if (ratio[s] > 1) cand.push_back(uint32_t(s));
    }
    std::stable_sort(cand.begin(), cand.end(), [&](uint32_t a, uint32_t b) { return ratio[a] > ratio[b]; });
    uint64_t carved = 0, kept = 0;
    for (uint32_t s : cand) {
      const size_t v = size_t(surface[s]);
      if (simple_point(g, v, link)) g.label[v] = kCarved, ++carved;
      else ++kept;
    }
    cr.surface_voxels = ns;
    cr.kept_topology = kept;
    cr.carved += carved;
    if (carved == 0) {
      cr.converged = true;
      ++it;
      break;
    }
  }
  // Fill back one-voxel pits and cracks (carved points with >= 4 of their 6 neighbours inside,
  // when that keeps the topology): the carved surface stays as thick as the grid can mesh.
  if (cr.carved > 0)
    for (int pass = 0; pass < 2; ++pass)
      for (size_t v = 0; v < g.label.size(); ++v) {
        if (g.label[v] != kCarved) continue;
        int in = 0;
        for (ptrdiff_t d : six) in += g.label[size_t(ptrdiff_t(v) + d)] == kInside;
        if (in >= 4 && simple_point(g, v, link)) g.label[v] = kInside, --cr.carved, ++cr.filled;
      }
  cr.iterations = it;
  cr.inside_after = cr.inside_before - cr.carved;
  cr.volume_after = double(cr.inside_after) * cell_volume;
  cr.seconds = seconds_since(t0);
  report(progress, "refine", 1);

  // The surface: bisection onto the silhouettes where the hull's, the edge's middle where carved.
  const auto t1 = Clock::now();
  const PointTest sil = h.inside;
  const PointTest test = [&g, sil](const Vec3d& p) {
    const Vec3d q = (p - g.origin) * (1 / g.voxel);
    const long i = std::lround(q.x), j = std::lround(q.y), k = std::lround(q.z);
    if (i < 0 || j < 0 || k < 0 || i >= long(g.px()) || j >= long(g.py()) || k >= long(g.pz())) return false;
    return g.label[g.index(size_t(i), size_t(j), size_t(k))] != kCarved && sil(p);
  };
  Mesh mesh = grid_surface(g, test, ho.refine_steps);
  report(progress, "surface", 1);
  hr.seconds_surface = seconds_since(t1);
  hr.vertices = uint32_t(mesh.positions.size());
  hr.faces = uint32_t(mesh.triangles.size());
  hr.volume = enclosed_volume(mesh);
  if (hull_out) *hull_out = hr;
  if (carve_out) *carve_out = cr;
  return mesh;
}

}  // namespace texforge
