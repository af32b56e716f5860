// Calibrated photos + masks for texture and capture (photo_views.hpp).
#include "apps/photo_views.hpp"

#include <filesystem>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "io/cameras.hpp"
#include "io/io.hpp"

namespace texforge::cli {

namespace fs = std::filesystem;

Image load_photo(const std::string& path) {
  Image img = io::read_image(path);
  if (img.type != PixelType::u8) throw Error(path, "photos must be 8-bit (this one has 16-bit or float pixels)");
  return img;
}

fs::path mask_path(const std::string& dir, const std::string& image_name) {
  const fs::path stem = fs::path(image_name).stem();
  fs::path p = fs::path(dir) / (stem.string() + ".png");
  if (!fs::exists(p)) p = fs::path(dir) / fs::path(image_name).filename();
  if (!fs::exists(p)) throw Error(p.string(), "mask not found for image " + image_name);
  return p;
}

Image load_mask(const std::string& dir, const std::string& image_name, const Image& photo) {
  const fs::path p = mask_path(dir, image_name);
  Image m = io::read_image(p.string());
  if (m.width != photo.width || m.height != photo.height)
    throw Error(p.string(), "mask is " + std::to_string(m.width) + "x" + std::to_string(m.height) + " but its photo is " +
                                std::to_string(photo.width) + "x" + std::to_string(photo.height));
  if (m.type != PixelType::u8) throw Error(p.string(), "masks must be 8-bit");
  // Keep one channel: alpha when there is one, else the first.
  Image one = make_image(m.width, m.height, 1, PixelType::u8, ColorSpace::linear);
  const int src = (m.channels == 2 || m.channels == 4) ? m.channels - 1 : 0;
  for (size_t i = 0; i < size_t(m.width) * m.height; ++i) one.data[i] = m.data[i * m.channels + src];
  return one;
}

std::vector<PhotoView> load_photo_views(const std::string& cameras, const std::string& images, const std::string& masks,
                                        bool middlebury_half_pixel, bool lazy) {
  io::CameraReadOptions co;
  if (middlebury_half_pixel) co.middlebury_pixel_centers = io::PixelCenters::half;
  const io::CameraSet cams = io::read_cameras(cameras, images, co);
  for (const std::string& w : cams.warnings) print_warning(w);
  if (cams.views.empty()) throw Error(cameras, "no cameras");
  std::vector<PhotoView> views;
  for (const io::CameraView& cv : cams.views) {
    PhotoView v;
    v.name = cv.image_path.empty() ? cv.name : cv.image_path;
    v.camera = cv.camera;
    if (cv.image_path.empty()) throw Error(cameras, "camera '" + cv.name + "' has no image");
    if (lazy) {
      if (!masks.empty()) mask_path(masks, cv.name);
      v.load = [path = cv.image_path, masks, name = cv.name](Image& image, Image& mask) {
        image = load_photo(path);
        if (!masks.empty()) mask = load_mask(masks, name, image);
      };
    } else {
      v.image = load_photo(cv.image_path);
      if (!masks.empty()) v.mask = load_mask(masks, cv.name, v.image);
    }
    views.push_back(std::move(v));
  }
  return views;
}

}  // namespace texforge::cli
