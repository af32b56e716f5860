// Internal: the container format and declared size of an image file, read from its header alone,
// so a decoder is never asked to allocate what a few hostile bytes claim (a 55-byte BMP can
// declare 1.6 GB of pixels, and OpenCV allocates before it notices the data is missing).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace texforge::io::detail {

enum class ImageContainer { png, jpeg, bmp, tiff, exr, webp, unknown };

struct ImageHeader {
  ImageContainer container = ImageContainer::unknown;
  uint64_t width = 0, height = 0;
  bool uncompressed = false;  // BMP BI_RGB / BI_BITFIELDS: pixel data must be present in full
  uint32_t bits_per_pixel = 0;  // BMP only
};

// Throws texforge::Error (naming `name`) when the header is cut short or inconsistent.
ImageHeader read_image_header(const std::vector<uint8_t>& bytes, const std::string& name);

// WebP's canvas size (libwebp reads it, in image_webp.cpp); throws naming `name` on a bad header.
ImageHeader webp_header(const std::vector<uint8_t>& bytes, const std::string& name);

// Throws unless the declared image can plausibly be decoded from `bytes`: at most 2^28 pixels,
// and no more decoded bytes than the best compression of the container allows for the file size.
void check_image_budget(const ImageHeader& h, size_t file_size, const std::string& name);

}  // namespace texforge::io::detail
