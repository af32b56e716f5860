// segment_silhouette: luminance, Otsu threshold, morphology, largest components (capture.hpp).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <vector>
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

// Light background: the largest per-channel difference from the background colour.
cv::Mat background_distance(const Image& photo, const std::array<int, 3>& bg) {
  cv::Mat d(photo.height, photo.width, CV_8U);
  const int c = photo.channels;
  for (int r = 0; r < photo.height; ++r) {
    const uint8_t* src = photo.row<uint8_t>(r);
    uint8_t* dst = d.ptr<uint8_t>(r);
    for (int x = 0; x < photo.width; ++x) {
      const uint8_t* p = src + size_t(x) * c;
      int m = 0;
      for (int k = 0; k < 3; ++k) m = std::max(m, std::abs(int(p[c >= 3 ? k : 0]) - bg[size_t(k)]));
      dst[x] = uint8_t(m);
    }
  }
  return d;
}

cv::Mat disk(int radius) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * radius + 1, 2 * radius + 1}); }

}  // namespace

Image segment_silhouette(const Image& photo, const SilhouetteOptions& o, SilhouetteReport* report) {
  if (photo.empty()) throw Error("segment_silhouette: empty photo");
  if (photo.type != PixelType::u8) throw Error("segment_silhouette: the photo must be 8-bit");
  SilhouetteReport r;
  // Dark background: luminance. Light background (the border's median luminance is above mid
  // grey): distance from the border's colour, so a light object on white still stands out.
  const std::array<int, 3> bg = border_median(photo);
  r.light_background = 0.2126 * bg[0] + 0.7152 * bg[1] + 0.0722 * bg[2] > 128;
  const cv::Mat y = r.light_background ? background_distance(photo, bg) : luminance(photo);

  // 1-2. Threshold (Otsu unless given), scaled down so dark parts of the object stay in.
  int t = o.threshold;
  if (t < 0 && r.light_background) {
    // Objects on white are often white themselves with dark details, so the feature has three
    // modes (background, object, details) and Otsu splits the wrong two: the threshold sits
    // just above the background's own spread instead (2 x the 99th percentile on the border).
    std::vector<uint8_t> border;
    for (int x = 0; x < y.cols; ++x) border.push_back(y.at<uint8_t>(0, x)), border.push_back(y.at<uint8_t>(y.rows - 1, x));
    for (int row = 1; row + 1 < y.rows; ++row) border.push_back(y.at<uint8_t>(row, 0)), border.push_back(y.at<uint8_t>(row, y.cols - 1));
    std::nth_element(border.begin(), border.begin() + border.size() * 99 / 100, border.end());
    t = std::max(10, 2 * int(border[border.size() * 99 / 100]));
  } else if (t < 0) {
    cv::Mat unused;
    r.otsu_threshold = int(cv::threshold(y, unused, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU));
    t = int(std::lround(r.otsu_threshold * o.threshold_scale));
  }
  t = std::clamp(t, 0, 254);
  r.threshold = t;
  cv::Mat fg;
  cv::threshold(y, fg, t, 255, cv::THRESH_BINARY);  // > t

  // 3. Closing bridges cracks and shadowed creases; opening removes specks of noise.
  if (o.close_radius > 0) cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, disk(o.close_radius), {-1, -1}, 1, cv::BORDER_REPLICATE);
  if (o.open_radius > 0) cv::morphologyEx(fg, fg, cv::MORPH_OPEN, disk(o.open_radius), {-1, -1}, 1, cv::BORDER_REPLICATE);

  // 4. Keep the largest component and those of comparable size (a product in several parts).
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  r.components = uint32_t(std::max(0, n - 1));
  int largest = 0;
  for (int i = 1; i < n; ++i) largest = std::max(largest, stats.at<int>(i, cv::CC_STAT_AREA));
  std::vector<uint8_t> keep(size_t(std::max(n, 1)), 0);
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= o.min_component_fraction * largest) keep[size_t(i)] = 1, ++r.components_kept;
  for (int row = 0; row < fg.rows; ++row) {
    const int* l = labels.ptr<int>(row);
    uint8_t* f = fg.ptr<uint8_t>(row);
    for (int x = 0; x < fg.cols; ++x) f[x] = keep[size_t(l[x])] ? 255 : 0;
  }

  // Background regions that do not reach the image border are holes in the object.
  if (o.fill_holes) {
    cv::Mat bg = 255 - fg;
    const int nb = cv::connectedComponents(bg, labels, 4, CV_32S);
    std::vector<uint8_t> outer(size_t(nb), 0);
    for (int x = 0; x < fg.cols; ++x) outer[size_t(labels.at<int>(0, x))] = outer[size_t(labels.at<int>(fg.rows - 1, x))] = 1;
    for (int row = 0; row < fg.rows; ++row) outer[size_t(labels.at<int>(row, 0))] = outer[size_t(labels.at<int>(row, fg.cols - 1))] = 1;
    for (int row = 0; row < fg.rows; ++row) {
      const int* l = labels.ptr<int>(row);
      uint8_t* f = fg.ptr<uint8_t>(row);
      for (int x = 0; x < fg.cols; ++x)
        if (!f[x] && !outer[size_t(l[x])]) f[x] = 255;
    }
  }

  Image mask = make_image(photo.width, photo.height, 1, PixelType::u8, ColorSpace::linear);
  size_t on = 0;
  for (int row = 0; row < fg.rows; ++row) {
    std::copy_n(fg.ptr<uint8_t>(row), fg.cols, mask.row<uint8_t>(row));
    on += size_t(cv::countNonZero(fg.row(row)));
  }
  r.foreground_fraction = double(on) / (double(fg.rows) * fg.cols);
  if (report) *report = r;
  return mask;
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
