// Internal: one decode/encode pair per image container, each in its own file and the only file
// that includes its library (libpng, libjpeg-turbo, libtiff, OpenEXR, stb_image for BMP reading).
// image_io.cpp checks headers and sizes first (image_header.hpp) and dispatches here.
//
// Contract for every decoder: bytes in, an RGB(A)-ordered Image out (8/16-bit tagged sRGB, float
// linear), or a texforge::Error naming `name`; nothing is printed (library warnings are silenced,
// library errors become the Error's message). Encoders take an image of a type the format holds
// (image_io.cpp checks) and return the file bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.hpp"

namespace texforge::io::detail {

Image decode_png(const std::vector<uint8_t>& bytes, const std::string& name);
// u8/u16; grey+alpha written as RGBA. Rows are filtered and deflated in parallel strips of about
// `strip_bytes` (image_png_write.cpp; tests pass small strips to get many).
std::vector<uint8_t> encode_png(const Image& img, size_t strip_bytes = size_t(256) << 10);

Image decode_jpeg(const std::vector<uint8_t>& bytes, const std::string& name);
std::vector<uint8_t> encode_jpeg(const Image& img, int quality);  // u8; alpha dropped

Image decode_bmp(const std::vector<uint8_t>& bytes, const std::string& name);
std::vector<uint8_t> encode_bmp(const Image& img);  // u8; grey as 8-bit palette, colour as 24-bit

Image decode_tiff(const std::vector<uint8_t>& bytes, const std::string& name);
std::vector<uint8_t> encode_tiff(const Image& img);  // u8/u16/f32, LZW; grey+alpha written as RGBA

Image decode_exr(const std::vector<uint8_t>& bytes, const std::string& name);
std::vector<uint8_t> encode_exr(const Image& img);  // f32, ZIP; channels Y, RGB or RGBA

Image decode_webp(const std::vector<uint8_t>& bytes, const std::string& name);  // encoder: io::encode_webp

Image decode_tga(const std::vector<uint8_t>& bytes, const std::string& name);
std::vector<uint8_t> encode_tga(const Image& img);

// The channel layout a writer stores for `channels` in (grey+alpha has no slot in most formats).
inline int stored_channels(int channels, bool keep_alpha) {
  if (channels == 2) return keep_alpha ? 4 : 1;
  if (channels == 4 && !keep_alpha) return 3;
  return channels;
}

// One pixel row of `img` re-laid out as `out_channels` (1, 3 or 4) in the image's own type.
void convert_row(const Image& img, int y, int out_channels, uint8_t* out);

}  // namespace texforge::io::detail
