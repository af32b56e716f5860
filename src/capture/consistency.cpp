// Multi-view consistency of segmented silhouettes: the other views' coarse hull per view, and
// kept holes it fills (capture.hpp: others_hull_masks, fill_holes_seen_by_others).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "capture/capture.hpp"
#include "core/error.hpp"

namespace texforge {

std::vector<Image> others_hull_masks(const std::vector<SilhouetteView>& views, const std::vector<size_t>& which, Vec3d box_min,
                                     Vec3d box_max, int resolution, int min_views) {
  const size_t n = views.size();
  std::vector<Image> out(n);
  if (which.empty() || n == 0) return out;
  const Vec3d ext = box_max - box_min;
  const double longest = std::max({ext.x, ext.y, ext.z});
  if (!(longest > 0) || resolution < 2) return out;
  const double h = longest / resolution;
  const int nx = int(std::ceil(ext.x / h)) + 1, ny = int(std::ceil(ext.y / h)) + 1, nz = int(std::ceil(ext.z / h)) + 1;
  const size_t np = size_t(nx) * size_t(ny) * size_t(nz);
  // Per point: how many views carve it (capped at 2) and which one when it is one; images it is in.
  std::vector<uint8_t> carvers(np, 0), in_images(np, 0);
  std::vector<uint16_t> carver(np, 0);
  auto point = [&](size_t idx) {
    const int i = int(idx % size_t(nx)), j = int((idx / size_t(nx)) % size_t(ny)), k = int(idx / (size_t(nx) * size_t(ny)));
    return box_min + Vec3d{i * h, j * h, k * h};
  };
  tbb::parallel_for(size_t(0), np, [&](size_t idx) {
    const Vec3d p = point(idx);
    int c = 0, seen = 0;
    uint16_t who = 0;
    for (size_t v = 0; v < n && c < 2; ++v) {
      const auto px = project(views[v].camera, p);
      if (!px) {  // behind a camera: carved by it
        ++c, who = uint16_t(v);
        continue;
      }
      const Image& m = views[v].mask;
      if (px->x < 0 || px->y < 0 || px->x >= m.width || px->y >= m.height) continue;
      ++seen;
      if (m.row<uint8_t>(int(px->y))[int(px->x)] < 128) ++c, who = uint16_t(v);
    }
    carvers[idx] = uint8_t(c), carver[idx] = who, in_images[idx] = uint8_t(std::min(seen, 255));
  });
  tbb::parallel_for(size_t(0), which.size(), [&](size_t w) {
    const size_t v = which[w];
    if (v >= n) return;
    const Camera& cam = views[v].camera;
    Image img = make_image(views[v].mask.width, views[v].mask.height, 1, PixelType::u8, ColorSpace::linear);
    cv::Mat m(img.height, img.width, CV_8U, img.data.data(), img.row_bytes());
    for (size_t idx = 0; idx < np; ++idx) {
      if (carvers[idx] > 1 || (carvers[idx] == 1 && carver[idx] != v) || in_images[idx] < min_views) continue;
      const Vec3d p = point(idx);
      const Vec3d c = world_to_camera(cam, p);
      if (!(c.z > 0)) continue;
      const auto px = project(cam, p);
      if (!px) continue;
      const double r = 0.6 * h * std::max(cam.fx, cam.fy) / c.z;  // a little over half the cell, projected
      cv::circle(m, {int(std::lround(px->x - 0.5)), int(std::lround(px->y - 0.5))}, std::max(1, int(std::ceil(r))), 255, cv::FILLED);
    }
    out[v] = std::move(img);
  });
  return out;
}

uint32_t fill_holes_seen_by_others(Image& mask, Image& labels, const Image& others, double share, SilhouetteReport& r) {
  if (mask.empty() || labels.empty() || others.empty()) return 0;
  if (labels.width != mask.width || labels.height != mask.height || others.width != mask.width || others.height != mask.height)
    throw Error("fill_holes_seen_by_others: the labels and others images must be of the mask's size");
  cv::Mat hole(mask.height, mask.width, CV_8U);
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) hole.at<uint8_t>(y, x) = labels.row<uint8_t>(y)[x] == kLabelHoleKept ? 255 : 0;
  cv::Mat comp;
  const int nc = cv::connectedComponents(hole, comp, 8, CV_32S);
  if (nc <= 1) return 0;
  std::vector<uint64_t> area(size_t(nc), 0), covered(size_t(nc), 0);
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (const int c = comp.at<int>(y, x)) ++area[size_t(c)], covered[size_t(c)] += others.row<uint8_t>(y)[x] >= 128;
  std::vector<uint8_t> fill(size_t(nc), 0);
  uint32_t filled = 0;
  for (int c = 1; c < nc; ++c)
    if (area[size_t(c)] && double(covered[size_t(c)]) >= share * double(area[size_t(c)])) {
      fill[size_t(c)] = 1, ++filled;
      r.hole_pixels_filled_by_views += area[size_t(c)];
      r.hole_pixels_kept -= std::min(r.hole_pixels_kept, area[size_t(c)]);
    }
  if (!filled) return 0;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (fill[size_t(comp.at<int>(y, x))]) mask.row<uint8_t>(y)[x] = 255, labels.row<uint8_t>(y)[x] = kLabelObject;
  r.holes_filled_by_views += filled;
  if (r.holes_kept >= filled) r.holes_kept -= filled;
  uint64_t on = 0;
  for (uint8_t m : mask.data) on += m >= 128;
  if (r.pixels) r.foreground_fraction = double(on) / double(r.pixels);
  return filled;
}

}  // namespace texforge
