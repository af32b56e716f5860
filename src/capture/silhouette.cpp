// segment_silhouette: luminance, Otsu threshold, morphology, largest components (capture.hpp).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <vector>
#include <chrono>
#include <cmath>

#include "capture/capture.hpp"
#include "core/error.hpp"

namespace texforge {

namespace {

// Y from the stored (sRGB-encoded) values: a dark background is dark in either encoding, and
// Otsu only needs a histogram that separates the two classes.
cv::Mat luminance(const Image& photo) {
  cv::Mat y(photo.height, photo.width, CV_8U);
  const int c = photo.channels;
  for (int r = 0; r < photo.height; ++r) {
    const uint8_t* src = photo.row<uint8_t>(r);
    uint8_t* dst = y.ptr<uint8_t>(r);
    for (int x = 0; x < photo.width; ++x) {
      const uint8_t* p = src + size_t(x) * c;
      dst[x] = c >= 3 ? uint8_t(std::lround(0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2])) : p[0];
    }
  }
  return y;
}

// Per-channel median of the image border: the background colour of a product photo.
std::array<int, 3> border_median(const Image& photo) {
  std::array<std::vector<uint8_t>, 3> v;
  const int c = photo.channels;
  auto add = [&](int x, int y) {
    const uint8_t* p = photo.row<uint8_t>(y) + size_t(x) * c;
    for (int k = 0; k < 3; ++k) v[size_t(k)].push_back(p[c >= 3 ? k : 0]);
  };
  for (int x = 0; x < photo.width; ++x) add(x, 0), add(x, photo.height - 1);
  for (int y = 1; y + 1 < photo.height; ++y) add(0, y), add(photo.width - 1, y);
  std::array<int, 3> m{};
  for (int k = 0; k < 3; ++k) {
    auto& a = v[size_t(k)];
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    m[size_t(k)] = a[a.size() / 2];
  }
  return m;
}

using Rgb = std::array<float, 3>;

Rgb pixel_rgb(const Image& im, int x, int y) {
  const uint8_t* p = im.row<uint8_t>(y) + size_t(x) * im.channels;
  return im.channels >= 3 ? Rgb{float(p[0]), float(p[1]), float(p[2])} : Rgb{float(p[0]), float(p[0]), float(p[0])};
}

float luma(const Rgb& p) { return 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2]; }

// The border's colours clustered by k-means (deterministic: centres start at luminance quantiles;
// Lloyd iterations). Clusters holding under 12% of the border are dropped (an object touching
// the border must not become background), the largest is always kept.
std::vector<Rgb> border_clusters(const Image& photo, int k) {
  std::vector<Rgb> px;
  for (int x = 0; x < photo.width; ++x) px.push_back(pixel_rgb(photo, x, 0)), px.push_back(pixel_rgb(photo, x, photo.height - 1));
  for (int y = 1; y + 1 < photo.height; ++y) px.push_back(pixel_rgb(photo, 0, y)), px.push_back(pixel_rgb(photo, photo.width - 1, y));
  k = std::clamp(k, 1, 8);
  std::vector<Rgb> sorted = px;
  std::sort(sorted.begin(), sorted.end(), [](const Rgb& a, const Rgb& b) { return luma(a) < luma(b); });
  std::vector<Rgb> c(static_cast<size_t>(k));
  for (int i = 0; i < k; ++i) c[size_t(i)] = sorted[(sorted.size() - 1) * size_t(2 * i + 1) / size_t(2 * k)];
  std::vector<int> label(px.size(), 0);
  std::vector<size_t> count(size_t(k), 0);
  for (int it = 0; it < 10; ++it) {
    std::vector<std::array<double, 3>> sum(size_t(k), {0, 0, 0});
    std::fill(count.begin(), count.end(), 0);
    for (size_t i = 0; i < px.size(); ++i) {
      int best = 0;
      float bd = 1e30f;
      for (int j = 0; j < k; ++j) {
        float d = 0;
        for (int ch = 0; ch < 3; ++ch) d += (px[i][size_t(ch)] - c[size_t(j)][size_t(ch)]) * (px[i][size_t(ch)] - c[size_t(j)][size_t(ch)]);
        if (d < bd) bd = d, best = j;
      }
      label[i] = best;
      ++count[size_t(best)];
      for (int ch = 0; ch < 3; ++ch) sum[size_t(best)][size_t(ch)] += px[i][size_t(ch)];
    }
    for (int j = 0; j < k; ++j)
      if (count[size_t(j)])
        for (int ch = 0; ch < 3; ++ch) c[size_t(j)][size_t(ch)] = float(sum[size_t(j)][size_t(ch)] / double(count[size_t(j)]));
  }
  const size_t largest = size_t(std::max_element(count.begin(), count.end()) - count.begin());
  std::vector<Rgb> kept;
  for (size_t j = 0; j < size_t(k); ++j)
    if (j == largest || double(count[j]) >= 0.12 * double(px.size())) kept.push_back(c[j]);
  return kept;
}

float max_diff(const Rgb& p, const Rgb& b) {
  return std::max({std::fabs(p[0] - b[0]), std::fabs(p[1] - b[1]), std::fabs(p[2] - b[2])});
}

// Light background / plate: the largest per-channel difference from the nearest background
// colour (a centre, or the plate's pixel).
cv::Mat background_distance(const Image& photo, const std::vector<Rgb>& centres, const Image* plate) {
  cv::Mat d(photo.height, photo.width, CV_8U);
  const int c = photo.channels, pc = plate ? plate->channels : 0;
  std::vector<std::array<int, 3>> ci;
  for (const Rgb& k : centres) ci.push_back({int(std::lround(k[0])), int(std::lround(k[1])), int(std::lround(k[2]))});
  for (int r = 0; r < photo.height; ++r) {
    const uint8_t* src = photo.row<uint8_t>(r);
    const uint8_t* pl = plate ? plate->row<uint8_t>(r) : nullptr;
    uint8_t* dst = d.ptr<uint8_t>(r);
    for (int x = 0; x < photo.width; ++x) {
      const uint8_t* p = src + size_t(x) * c;
      const int p0 = p[0], p1 = p[c >= 3 ? 1 : 0], p2 = p[c >= 3 ? 2 : 0];
      int m = 255;
      if (pl) {
        const uint8_t* q = pl + size_t(x) * pc;
        m = std::max({std::abs(p0 - q[0]), std::abs(p1 - q[pc >= 3 ? 1 : 0]), std::abs(p2 - q[pc >= 3 ? 2 : 0])});
      } else
        for (const auto& k : ci) m = std::min(m, std::max({std::abs(p0 - k[0]), std::abs(p1 - k[1]), std::abs(p2 - k[2])}));
      dst[x] = uint8_t(std::min(m, 255));
    }
  }
  return d;
}

// Light background, no plate: the colour a pixel has beyond a brightness change of the background.
// Per pixel of a 3x3 box-filtered copy (render / sensor noise), against each background centre b
// of luminance >= 16: the largest per-channel difference between the pixel p and b scaled to p's
// luminance (|p - (Y_p / Y_b) b|), relative to p's luminance (x 64 / max(Y_p, 16): a dark pixel's
// colour differences are small in absolute terms); the smallest over the centres. A fold or a
// shadow of a backdrop is the backdrop darker (~0); a coloured object in shade is not, though its
// luminance is near a dark backdrop colour's.
cv::Mat chroma_distance(const Image& photo, const std::vector<Rgb>& centres) {
  cv::Mat d = cv::Mat::zeros(photo.height, photo.width, CV_8U);
  std::vector<std::pair<Rgb, float>> bs;
  for (const Rgb& c : centres)
    if (const float yb = luma(c); yb >= 16) bs.push_back({c, yb});
  if (bs.empty() || photo.channels < 3) return d;
  const cv::Mat m(photo.height, photo.width, CV_8UC(photo.channels), const_cast<uint8_t*>(photo.data.data()), photo.row_bytes());
  cv::Mat rgb;
  if (photo.channels == 4) cv::cvtColor(m, rgb, cv::COLOR_RGBA2RGB);
  else rgb = m;
  cv::Mat f;
  rgb.convertTo(f, CV_32FC3);
  cv::blur(f, f, {3, 3}, {-1, -1}, cv::BORDER_REPLICATE);
  for (int r = 0; r < photo.height; ++r) {
    const cv::Vec3f* src = f.ptr<cv::Vec3f>(r);
    uint8_t* dst = d.ptr<uint8_t>(r);
    for (int x = 0; x < photo.width; ++x) {
      const Rgb p{src[x][0], src[x][1], src[x][2]};
      const float yp = luma(p);
      float best = 255;
      for (const auto& [b, yb] : bs) {
        const float s = yp / yb;
        best = std::min(best, std::max({std::fabs(p[0] - s * b[0]), std::fabs(p[1] - s * b[1]), std::fabs(p[2] - s * b[2])}));
      }
      dst[x] = uint8_t(std::lround(std::min(64 * best / std::max(yp, 16.0f), 255.0f)));
    }
  }
  return d;
}

std::vector<uint8_t> border_values(const cv::Mat& y) {
  std::vector<uint8_t> border;
  for (int x = 0; x < y.cols; ++x) border.push_back(y.at<uint8_t>(0, x)), border.push_back(y.at<uint8_t>(y.rows - 1, x));
  for (int row = 1; row + 1 < y.rows; ++row) border.push_back(y.at<uint8_t>(row, 0)), border.push_back(y.at<uint8_t>(row, y.cols - 1));
  return border;
}

int percentile(std::vector<uint8_t> v, int pct) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + ptrdiff_t(v.size() * size_t(pct) / 100), v.end());
  return v[v.size() * size_t(pct) / 100];
}

cv::Mat disk(int radius) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * radius + 1, 2 * radius + 1}); }

// Shadow pixels of the foreground: darker than the background colour by a ratio in range, of
// the same chromaticity, on a weak gradient. Returns a 255/0 mask.
cv::Mat shadow_pixels_in(const Image& photo, const cv::Mat& fg, const std::vector<Rgb>& centres, const Image* plate,
                         const SilhouetteOptions& o) {
  // On a 5x5 box-filtered copy: sensor noise would otherwise swamp the chromaticity test.
  auto to_rgb32 = [](const Image& im) {
    const cv::Mat m(im.height, im.width, CV_8UC(im.channels), const_cast<uint8_t*>(im.data.data()), im.row_bytes());
    cv::Mat rgb8, f;
    if (im.channels == 3) rgb8 = m;
    else if (im.channels == 4) cv::cvtColor(m, rgb8, cv::COLOR_RGBA2RGB);
    else if (im.channels == 1) cv::cvtColor(m, rgb8, cv::COLOR_GRAY2RGB);
    else {
      std::vector<cv::Mat> ch;
      cv::split(m, ch);
      cv::merge(std::vector<cv::Mat>{ch[0], ch[0], ch[0]}, rgb8);
    }
    rgb8.convertTo(f, CV_32FC3);
    cv::blur(f, f, {5, 5}, {-1, -1}, cv::BORDER_REPLICATE);
    return f;
  };
  const cv::Mat rgb = to_rgb32(photo);
  const cv::Mat prgb = plate ? to_rgb32(*plate) : cv::Mat();
  cv::Mat lum;
  cv::transform(rgb, lum, cv::Matx13f(0.2126f, 0.7152f, 0.0722f));
  cv::Mat gx, gy;
  cv::Sobel(lum, gx, CV_32F, 1, 0, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Sobel(lum, gy, CV_32F, 0, 1, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Mat out = cv::Mat::zeros(photo.height, photo.width, CV_8U);
  auto chroma = [](const Rgb& p) {
    const float s = std::max(1.0f, p[0] + p[1] + p[2]);
    return Rgb{p[0] / s, p[1] / s, p[2] / s};
  };
  std::vector<Rgb> cc;
  for (const Rgb& c : centres) cc.push_back(chroma(c));
  for (int r = 0; r < photo.height; ++r)
    for (int x = 0; x < photo.width; ++x) {
      if (!fg.at<uint8_t>(r, x)) continue;
      const float g = std::hypot(gx.at<float>(r, x), gy.at<float>(r, x));
      if (g >= o.shadow_gradient) continue;
      const cv::Vec3f& v = rgb.at<cv::Vec3f>(r, x);
      const Rgb p{v[0], v[1], v[2]}, pc = chroma(p);
      const float yp = luma(p);
      auto test = [&](const Rgb& b, const Rgb& bc) {
        const float yb = luma(b);
        if (yb < 16) return false;
        const float ratio = yp / yb;
        return ratio >= o.shadow_min_ratio && ratio <= o.shadow_max_ratio && max_diff(pc, bc) <= o.shadow_chroma;
      };
      bool s = false;
      if (plate) {
        const cv::Vec3f& q = prgb.at<cv::Vec3f>(r, x);
        const Rgb b{q[0], q[1], q[2]};
        s = test(b, chroma(b));
      } else
        for (size_t j = 0; j < centres.size() && !s; ++j) s = test(centres[j], cc[j]);
      if (s) out.at<uint8_t>(r, x) = 255;
    }
  // The shadow's rim along the object: the filter mixes object and shadow there (a strong
  // gradient), so foreground pixels next to shadow pixels are tested unfiltered, without the
  // gradient test, grown 3 pixels deep.
  for (int pass = 0; pass < 3; ++pass) {
    cv::Mat ring;
    cv::dilate(out, ring, cv::Mat::ones(3, 3, CV_8U));
    ring &= fg & ~out;
    cv::Mat next = out.clone();
    for (int r = 0; r < photo.height; ++r)
      for (int x = 0; x < photo.width; ++x) {
        if (!ring.at<uint8_t>(r, x)) continue;
        const Rgb p = pixel_rgb(photo, x, r), pc = chroma(p);
        const float yp = luma(p);
        auto test = [&](const Rgb& b) {
          const float yb = luma(b);
          return yb >= 16 && yp >= o.shadow_min_ratio * yb && yp <= o.shadow_max_ratio * yb && max_diff(pc, chroma(b)) <= 2 * o.shadow_chroma;
        };
        bool s = false;
        if (plate) {
          const cv::Vec3f& q = prgb.at<cv::Vec3f>(r, x);
          s = test({q[0], q[1], q[2]});
        } else
          for (size_t j = 0; j < centres.size() && !s; ++j) s = test(centres[j]);
        if (s) next.at<uint8_t>(r, x) = 255;
      }
    out = next;
  }
  // A shadow fades into the floor; a grey part of the object (a hoof, a dark handle) ends at a
  // step. Per connected region of shadow pixels: the mean relative luminance step to the
  // background pixels next to it (4-neighbours outside the foreground); regions with a step above
  // `shadow_edge`, or that touch no background, stay object.
  cv::Mat comp;
  const int nc = cv::connectedComponents(out, comp, 8, CV_32S);
  std::vector<double> step(size_t(nc), 0);
  std::vector<uint32_t> contacts(size_t(nc), 0);
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  for (int r = 0; r < photo.height; ++r)
    for (int x = 0; x < photo.width; ++x) {
      const int c = comp.at<int>(r, x);
      if (!c) continue;
      const float yp = luma(pixel_rgb(photo, x, r));
      for (int k = 0; k < 4; ++k) {
        const int xx = x + dx[k], yy = r + dy[k];
        if (xx < 0 || yy < 0 || xx >= photo.width || yy >= photo.height || fg.at<uint8_t>(yy, xx)) continue;
        const float yb = std::max(1.0f, luma(pixel_rgb(photo, xx, yy)));
        step[size_t(c)] += std::max(0.0f, (yb - yp) / yb);
        ++contacts[size_t(c)];
      }
    }
  std::vector<uint8_t> keep(size_t(nc), 0);
  for (int c = 1; c < nc; ++c) keep[size_t(c)] = contacts[size_t(c)] && step[size_t(c)] / contacts[size_t(c)] <= o.shadow_edge;
  for (int r = 0; r < photo.height; ++r)
    for (int x = 0; x < photo.width; ++x)
      if (!keep[size_t(comp.at<int>(r, x))]) out.at<uint8_t>(r, x) = 0;
  return out;
}

Image crop(const Image& im, const cv::Rect& r) {
  Image out = make_image(r.width, r.height, im.channels, im.type, im.color_space);
  const size_t px = size_t(im.channels) * bytes_per_channel(im.type);
  for (int y = 0; y < r.height; ++y) std::copy_n(im.row<uint8_t>(r.y + y) + px * size_t(r.x), px * size_t(r.width), out.row<uint8_t>(y));
  return out;
}

// shadow_pixels_in on the foreground's bounding box (+ 8 pixels): shadows are foreground.
cv::Mat shadow_pixels(const Image& photo, const cv::Mat& fg, const std::vector<Rgb>& centres, const Image* plate,
                      const SilhouetteOptions& options) {
  // A plate is the exact background: the faint outer penumbra (darkened by under 10%) is above
  // its low threshold, so the ratio test reaches up to 0.97 there.
  SilhouetteOptions o = options;
  if (plate) o.shadow_max_ratio = std::max(o.shadow_max_ratio, 0.97);
  cv::Mat out = cv::Mat::zeros(fg.size(), CV_8U);
  const cv::Rect box = cv::boundingRect(fg);
  if (box.empty()) return out;
  const cv::Rect r = cv::Rect(box.x - 8, box.y - 8, box.width + 16, box.height + 16) & cv::Rect(0, 0, fg.cols, fg.rows);
  const Image pc = crop(photo, r);
  const Image qc = plate ? crop(*plate, r) : Image{};
  shadow_pixels_in(pc, fg(r).clone(), centres, plate ? &qc : nullptr, o).copyTo(out(r));
  return out;
}

// Keeps the largest 8-connected component and those of comparable size.
void keep_components(cv::Mat& fg, double min_fraction, SilhouetteReport& r) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  r.components = uint32_t(std::max(0, n - 1));
  r.components_kept = 0;
  int largest = 0;
  for (int i = 1; i < n; ++i) largest = std::max(largest, stats.at<int>(i, cv::CC_STAT_AREA));
  std::vector<uint8_t> keep(size_t(std::max(n, 1)), 0);
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_fraction * largest) keep[size_t(i)] = 1, ++r.components_kept;
  for (int row = 0; row < fg.rows; ++row) {
    const int* l = labels.ptr<int>(row);
    uint8_t* f = fg.ptr<uint8_t>(row);
    for (int x = 0; x < fg.cols; ++x) f[x] = keep[size_t(l[x])] ? 255 : 0;
  }
}

// Background regions that do not reach the image border are holes in the object: filled, or
// kept (marked 255 in `kept`) as the mode says.
void resolve_holes(cv::Mat& fg, const cv::Mat& feature, const cv::Mat& shadow, int background_level, const SilhouetteOptions& o,
                   SilhouetteReport& r, cv::Mat& kept) {
  kept = cv::Mat::zeros(fg.size(), CV_8U);
  r.holes_kept = r.holes_filled = 0;
  r.hole_pixels_kept = r.hole_pixels_filled = 0;
  if (o.fill_holes == HoleFill::none) return;
  cv::Mat labels;
  const cv::Mat bg = 255 - fg;
  const int nb = cv::connectedComponents(bg, labels, 4, CV_32S);
  std::vector<uint8_t> outer(size_t(nb), 0);
  for (int x = 0; x < fg.cols; ++x) outer[size_t(labels.at<int>(0, x))] = outer[size_t(labels.at<int>(fg.rows - 1, x))] = 1;
  for (int row = 0; row < fg.rows; ++row) outer[size_t(labels.at<int>(row, 0))] = outer[size_t(labels.at<int>(row, fg.cols - 1))] = 1;
  // Per region: its feature histogram (shadow pixels count as background, feature 0).
  std::vector<std::array<uint32_t, 256>> hist(static_cast<size_t>(nb));
  std::vector<uint64_t> area(size_t(nb), 0);
  for (auto& h : hist) h.fill(0);
  uint64_t object = 0;
  for (int row = 0; row < fg.rows; ++row)
    for (int x = 0; x < fg.cols; ++x) {
      if (fg.at<uint8_t>(row, x)) {
        ++object;
        continue;
      }
      const size_t l = size_t(labels.at<int>(row, x));
      if (outer[l]) continue;
      ++area[l];
      ++hist[l][!shadow.empty() && shadow.at<uint8_t>(row, x) ? 0 : feature.at<uint8_t>(row, x)];
    }
  std::vector<uint8_t> fill(size_t(nb), 0);
  for (size_t l = 1; l < size_t(nb); ++l) {
    if (outer[l] || !area[l]) continue;
    bool keep = false;
    if (o.fill_holes == HoleFill::automatic && double(area[l]) >= o.hole_min_fraction * double(object)) {
      uint64_t acc = 0;
      int median = 255;
      for (int v = 0; v < 256; ++v)
        if ((acc += hist[l][size_t(v)]) * 2 >= area[l]) {
          median = v;
          break;
        }
      keep = median <= background_level;
    }
    fill[l] = !keep;
    if (keep) ++r.holes_kept, r.hole_pixels_kept += area[l];
    else ++r.holes_filled, r.hole_pixels_filled += area[l];
  }
  for (int row = 0; row < fg.rows; ++row) {
    const int* l = labels.ptr<int>(row);
    uint8_t* f = fg.ptr<uint8_t>(row);
    uint8_t* k = kept.ptr<uint8_t>(row);
    for (int x = 0; x < fg.cols; ++x)
      if (!f[x] && !outer[size_t(l[x])]) (fill[size_t(l[x])] ? f[x] : k[x]) = 255;
  }
}

// GrabCut refinement of `fg` at a reduced resolution, snapped back to `edges` (the full-resolution
// automatic mask) in a band around the boundary.
cv::Mat grabcut_refine(const Image& photo, const cv::Mat& fg, const cv::Mat& edges,
                       const SilhouetteOptions& o) {
  const int w = photo.width, h = photo.height;
  const double s = std::min(1.0, double(std::max(16, o.grabcut_size)) / double(std::max(w, h)));
  const int sw = std::max(1, int(std::lround(w * s))), sh = std::max(1, int(std::lround(h * s)));
  cv::Mat bgr(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r)
    for (int x = 0; x < w; ++x) {
      const Rgb p = pixel_rgb(photo, x, r);
      bgr.at<cv::Vec3b>(r, x) = cv::Vec3b(uint8_t(p[2]), uint8_t(p[1]), uint8_t(p[0]));
    }
  cv::Mat small, sfg;
  cv::resize(bgr, small, {sw, sh}, 0, 0, cv::INTER_AREA);
  cv::resize(fg, sfg, {sw, sh}, 0, 0, cv::INTER_AREA);
  cv::Mat sure_fg;
  const int erode = std::max(1, std::max(sw, sh) / 40);
  cv::erode(sfg >= 128, sure_fg, disk(erode));
  cv::Mat mask(sh, sw, CV_8U);
  const int band = std::max(1, std::max(sw, sh) / 100);
  for (int r = 0; r < sh; ++r)
    for (int x = 0; x < sw; ++x) {
      uint8_t m = sfg.at<uint8_t>(r, x) >= 128 ? cv::GC_PR_FGD : cv::GC_PR_BGD;
      if (sure_fg.at<uint8_t>(r, x)) m = cv::GC_FGD;
      if (r < band || x < band || r >= sh - band || x >= sw - band) m = cv::GC_BGD;
      mask.at<uint8_t>(r, x) = m;
    }
  if (cv::countNonZero(mask == cv::GC_FGD) == 0 || cv::countNonZero(mask == cv::GC_BGD) == 0) return fg.clone();
  cv::Mat bgd, fgd;
  cv::theRNG().state = 0x1337;  // grabCut's k-means starts from the (thread-local) RNG: deterministic
  cv::grabCut(small, mask, cv::Rect(), bgd, fgd, std::max(1, o.grabcut_iterations), cv::GC_INIT_WITH_MASK);
  cv::Mat sres = (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD), res;
  cv::resize(sres, res, {w, h}, 0, 0, cv::INTER_LINEAR);
  res = res >= 128;
  // Snap: near the boundary, the full-resolution mask decides.
  cv::Mat grown, shrunk;
  const int snap = int(std::ceil(1.0 / s)) + 1;
  cv::dilate(res, grown, disk(snap));
  cv::erode(res, shrunk, disk(snap));
  cv::Mat bandm = grown & ~shrunk;
  edges.copyTo(res, bandm);
  return res;
}

}  // namespace

Image segment_silhouette(const Image& photo, const SilhouetteOptions& o, SilhouetteReport* report, const Image* plate, Image* labels_out,
                         Image* strong_out) {
  const auto t0 = std::chrono::steady_clock::now();
  if (photo.empty()) throw Error("segment_silhouette: empty photo");
  if (photo.type != PixelType::u8) throw Error("segment_silhouette: the photo must be 8-bit");
  if (plate && (plate->empty() || plate->type != PixelType::u8 || plate->width != photo.width || plate->height != photo.height))
    throw Error("segment_silhouette: the background plate must be an 8-bit image of the photo's size (" + std::to_string(photo.width) +
                "x" + std::to_string(photo.height) + ")");
  SilhouetteReport r;
  r.pixels = uint64_t(photo.width) * uint64_t(photo.height);
  r.plate = plate != nullptr;
  // Dark background: luminance. Light background (the border's median luminance is above mid
  // grey) or a plate: distance from the background model, so a light object on white still
  // stands out.
  const std::array<int, 3> bgm = border_median(photo);
  const std::vector<Rgb> centres = border_clusters(photo, o.background_clusters);
  r.background_clusters = plate ? 0 : uint32_t(centres.size());
  // A dark backdrop that is not black everywhere (lit cloth, a grey floor under a black wall) is
  // modelled by its colours too: luminance would make the lit part object.
  const bool lit_centre = std::any_of(centres.begin(), centres.end(), [](const Rgb& c) { return luma(c) >= 40; });
  r.light_background = plate || lit_centre || 0.2126 * bgm[0] + 0.7152 * bgm[1] + 0.0722 * bgm[2] > 128;
  const cv::Mat y = r.light_background ? background_distance(photo, centres, plate) : luminance(photo);
  const std::vector<uint8_t> border = border_values(y);

  // Threshold (Otsu unless given), scaled down so dark parts of the object stay in.
  int t = o.threshold;
  if (t < 0 && r.light_background) {
    // Objects on white are often white themselves with dark details, so the feature has three
    // modes (background, object, details) and Otsu splits the wrong two: the threshold sits
    // just above the background's own spread instead (2 x the 99th percentile on the border).
    t = std::max(10, 2 * percentile(border, 99));
  } else if (t < 0) {
    cv::Mat unused;
    r.otsu_threshold = int(cv::threshold(y, unused, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU));
    // Every split inside an empty stretch of the histogram scores the same and OpenCV returns its
    // lowest end: take the stretch's middle (a clean backdrop's noise ends well below the object).
    std::array<uint32_t, 256> hist{};
    for (int row = 0; row < y.rows; ++row)
      for (int x = 0; x < y.cols; ++x) ++hist[y.at<uint8_t>(row, x)];
    int next = r.otsu_threshold + 1;
    while (next < 256 && !hist[size_t(next)]) ++next;
    if (next < 256 && next > r.otsu_threshold + 1) r.otsu_threshold = (r.otsu_threshold + next) / 2;
    t = int(std::lround(r.otsu_threshold * o.threshold_scale));
  }
  t = std::clamp(t, 0, 254);
  r.threshold = t;
  // As background-like as the border: a hole with this median feature shows the background.
  const int background_level = int(std::lround(1.5 * percentile(border, 95))) + 4;
  cv::Mat fg;
  cv::threshold(y, fg, t, 255, cv::THRESH_BINARY);  // > t
  // Chromaticity (light background, no plate): object too where the colour differs from the
  // backdrop's beyond the border's own spread (2 x its 99th percentile, at least
  // `chroma_threshold_min`): a coloured object in shade next to a dark fold or shadow.
  cv::Mat strong;  // strongly object (strong_out)
  if (strong_out) {
    if (plate) strong = y > std::min(254, 3 * t);
    else if (!r.light_background) strong = y > std::min(254, 2 * t);
    else {
      // Brighter than the nearest backdrop colour by 2 t (a shadow or fold is darker).
      strong = cv::Mat::zeros(y.size(), CV_8U);
      for (int row = 0; row < y.rows; ++row)
        for (int x = 0; x < y.cols; ++x) {
          if (y.at<uint8_t>(row, x) <= std::min(254, 2 * t)) continue;
          const Rgb p = pixel_rgb(photo, x, row);
          float bd = 1e30f, yb = 0;
          for (const Rgb& c : centres)
            if (const float d = max_diff(p, c); d < bd) bd = d, yb = luma(c);
          if (luma(p) > yb) strong.at<uint8_t>(row, x) = 255;
        }
    }
  }
  if (o.chroma && r.light_background && !plate) {
    const cv::Mat c = chroma_distance(photo, centres);
    const std::vector<uint8_t> cb = border_values(c);
    const int tc = std::clamp(std::max(o.chroma_threshold_min, 2 * percentile(cb, 99)), 0, 254);
    r.chroma_threshold = tc;
    cv::Mat fc;
    cv::threshold(c, fc, tc, 255, cv::THRESH_BINARY);
    // The 3x3 filter spreads an object's colour one pixel onto the backdrop: take that back.
    cv::erode(fc, fc, cv::Mat::ones(3, 3, CV_8U), {-1, -1}, 1, cv::BORDER_REPLICATE);
    r.chroma_pixels = uint64_t(cv::countNonZero(fc & ~fg));
    fg |= fc;
    if (strong_out) strong |= c > std::min(254, 2 * tc);
  }

  // Shadows: darker, same chromaticity, smooth.
  cv::Mat shadow;
  // (Not on a black background: nothing there is darker with the same chromaticity.)
  const bool lit_background = plate || std::any_of(centres.begin(), centres.end(), [](const Rgb& c) { return luma(c) >= 16; });
  if (o.shadows && lit_background) {
    shadow = shadow_pixels(photo, fg, centres, plate, o);
    fg.setTo(0, shadow);
  }

  // Closing bridges cracks and shadowed creases; opening removes specks of noise.
  if (o.close_radius > 0) cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, disk(o.close_radius), {-1, -1}, 1, cv::BORDER_REPLICATE);
  if (o.open_radius > 0) cv::morphologyEx(fg, fg, cv::MORPH_OPEN, disk(o.open_radius), {-1, -1}, 1, cv::BORDER_REPLICATE);
  const cv::Mat edges = fg.clone();

  keep_components(fg, o.min_component_fraction, r);
  cv::Mat kept;
  resolve_holes(fg, y, shadow, background_level, o, r, kept);

  cv::Mat before;
  if (o.segmenter == Segmenter::grabcut && cv::countNonZero(fg) > 0) {
    before = fg.clone();
    fg = grabcut_refine(photo, fg, edges, o);
    keep_components(fg, o.min_component_fraction, r);
    resolve_holes(fg, y, shadow, background_level, o, r, kept);
    r.grabcut_removed = uint64_t(cv::countNonZero(before & ~fg));
    r.grabcut_added = uint64_t(cv::countNonZero(fg & ~before));
  }

  Image mask = make_image(photo.width, photo.height, 1, PixelType::u8, ColorSpace::linear);
  Image labels = labels_out ? make_image(photo.width, photo.height, 1, PixelType::u8, ColorSpace::linear) : Image{};
  size_t on = 0;
  for (int row = 0; row < fg.rows; ++row) {
    std::copy_n(fg.ptr<uint8_t>(row), fg.cols, mask.row<uint8_t>(row));
    on += size_t(cv::countNonZero(fg.row(row)));
    const uint8_t* fr = fg.ptr<uint8_t>(row);
    const uint8_t* br = before.empty() ? nullptr : before.ptr<uint8_t>(row);
    const uint8_t* sr = shadow.empty() ? nullptr : shadow.ptr<uint8_t>(row);
    if (!labels_out) continue;
    for (int x = 0; x < fg.cols; ++x) {
      const bool f = fr[x], b = br && br[x];
      const bool sh = sr && sr[x];
      uint8_t l = kLabelBackground;
      if (f) l = br && !b ? kLabelGrabcutAdded : kLabelObject;
      else if (kept.at<uint8_t>(row, x)) l = kLabelHoleKept;
      else if (b) l = kLabelGrabcutRemoved;
      else if (sh) l = kLabelShadow;
      labels.row<uint8_t>(row)[x] = l;
    }
  }
  if (!shadow.empty()) r.shadow_pixels = uint64_t(cv::countNonZero(shadow & ~fg));
  r.foreground_fraction = double(on) / (double(fg.rows) * fg.cols);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (labels_out) *labels_out = std::move(labels);
  if (strong_out) {
    *strong_out = make_image(photo.width, photo.height, 1, PixelType::u8, ColorSpace::linear);
    for (int row = 0; row < strong.rows; ++row) std::copy_n(strong.ptr<uint8_t>(row), strong.cols, strong_out->row<uint8_t>(row));
  }
  if (report) *report = r;
  return mask;
}

void apply_view_consistency(Image& mask, Image* labels, const Image& projection, const Image& strong, int margin, SilhouetteReport& r) {
  if (mask.empty()) return;
  const auto same = [&](const Image& im) { return im.width == mask.width && im.height == mask.height && im.channels == 1; };
  if (!same(projection) || (!strong.empty() && !same(strong)) || (labels && !labels->empty() && !same(*labels)))
    throw Error("apply_view_consistency: the projection, strong and labels images must be 1 channel of the mask's size");
  const Image near = dilate_mask(projection, margin);
  r.inconsistent_pixels = r.inconsistent_kept = 0;
  for (int y = 0; y < mask.height; ++y) {
    uint8_t* m = mask.row<uint8_t>(y);
    const uint8_t* p = near.row<uint8_t>(y);
    const uint8_t* s = strong.empty() ? nullptr : strong.row<uint8_t>(y);
    uint8_t* l = labels && !labels->empty() ? labels->row<uint8_t>(y) : nullptr;
    for (int x = 0; x < mask.width; ++x) {
      if (m[x] < 128 || p[x] >= 128) continue;
      if (s && s[x] >= 128) {
        ++r.inconsistent_kept;
        continue;
      }
      m[x] = 0;
      ++r.inconsistent_pixels;
      if (l) l[x] = kLabelInconsistent;
    }
  }
  if (r.pixels) r.foreground_fraction -= double(r.inconsistent_pixels) / double(r.pixels);
}

Image silhouette_debug_image(const Image& photo, const Image& labels) {
  if (photo.empty() || labels.width != photo.width || labels.height != photo.height || labels.channels != 1)
    throw Error("silhouette_debug_image: labels must be 1 channel of the photo's size");
  static const uint8_t colour[7][3] = {{0, 0, 0}, {0, 0, 0}, {40, 110, 255}, {255, 220, 0}, {230, 0, 230}, {255, 30, 30}, {0, 220, 60}};
  Image out = make_image(photo.width, photo.height, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x) {
      const Rgb p = pixel_rgb(photo, x, y);
      const uint8_t l = std::min<uint8_t>(labels.row<uint8_t>(y)[x], 6);
      uint8_t* d = out.row<uint8_t>(y) + 3 * size_t(x);
      for (int c = 0; c < 3; ++c) {
        float v = p[size_t(c)];
        if (l == kLabelBackground) v = 0.25f * v + 20;
        else if (l != kLabelObject) v = 0.35f * v + 0.65f * colour[l][c];
        d[c] = uint8_t(std::clamp(v, 0.0f, 255.0f));
      }
    }
  return out;
}

Image dilate_mask(const Image& mask, int radius) {
  if (radius <= 0 || mask.empty()) return mask;
  if (mask.type != PixelType::u8 || mask.channels != 1) throw Error("dilate_mask: the mask must be 1-channel 8-bit");
  Image out = mask;
  const cv::Mat src(mask.height, mask.width, CV_8U, const_cast<uint8_t*>(mask.data.data()), mask.row_bytes());
  cv::Mat dst(out.height, out.width, CV_8U, out.data.data(), out.row_bytes());
  cv::dilate(src, dst, disk(radius), {-1, -1}, 1, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace texforge
