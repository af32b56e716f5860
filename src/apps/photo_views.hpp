// Calibrated photos for the commands that read them (texture, capture): cameras in any
// io/cameras.hpp format, their 8-bit photos, and optional masks from a folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "photo/photo.hpp"

namespace texforge::cli {

// An 8-bit RGB(A) or grey photo, as the photo module wants it.
Image load_photo(const std::string& path);

// The mask file for an image: DIR/<image stem>.png (or the same file name); throws when absent.
std::filesystem::path mask_path(const std::string& dir, const std::string& image_name);

// The mask for an image: DIR/<image stem>.png (or the same file name), reduced to 1 channel
// (alpha when there is one, else the first), the photo's size.
Image load_mask(const std::string& dir, const std::string& image_name, const Image& photo);

// Every camera of CAMERAS with its photo (looked up in `images` when given) and, when `masks` is
// given, its mask. `lazy`: photos and masks are decoded on demand (PhotoView::load), a missing
// mask file is still reported now. Warnings are printed. Throws texforge::Error for no cameras,
// a camera without an image, or (not lazy) an unreadable photo or mask.
std::vector<PhotoView> load_photo_views(const std::string& cameras, const std::string& images, const std::string& masks,
                                        bool middlebury_half_pixel, bool lazy = false);

}  // namespace texforge::cli
