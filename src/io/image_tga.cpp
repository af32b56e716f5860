// TGA (Truevision), our own reader and writer: types 2/3 (uncompressed true-colour / grey) and
// 10/11 (RLE), 8-bit grey, 24-bit BGR and 32-bit BGRA pixels, bottom-left (default) or top-left
// origin.
#include <algorithm>
#include <cstring>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

namespace texforge::io::detail {


Image decode_tga(const std::vector<uint8_t>& b, const std::string& name) {
  if (b.size() < 18) throw Error(name, "cannot decode image: TGA header truncated (" + std::to_string(b.size()) + " bytes)");
  const int id_length = b[0], cmap_type = b[1], type = b[2];
  const int cmap_length = b[5] | b[6] << 8, cmap_bits = b[7];
  const int width = b[12] | b[13] << 8, height = b[14] | b[15] << 8, depth = b[16], desc = b[17];
  if (type == 1 || type == 9) throw Error(name, "colour-mapped TGA is not supported");
  if (type != 2 && type != 3 && type != 10 && type != 11) throw Error(name, "cannot decode image: TGA image type " + std::to_string(type) + " is not supported");
  const bool grey = type == 3 || type == 11, rle = type >= 10;
  if ((grey && depth != 8) || (!grey && depth != 24 && depth != 32)) {
    throw Error(name, "TGA pixel depth " + std::to_string(depth) + " is not supported (8-bit grey, 24 or 32-bit colour)");
  }
  if (width == 0 || height == 0) throw Error(name, "cannot decode image: TGA size " + std::to_string(width) + "x" + std::to_string(height));
  const size_t bpp = size_t(depth / 8);
  size_t at = 18 + size_t(id_length) + (cmap_type == 1 ? size_t(cmap_length) * size_t((cmap_bits + 7) / 8) : 0);
  if (at > b.size()) throw Error(name, "cannot decode image: TGA truncated before the pixels");

  const size_t pixels = size_t(width) * size_t(height);
  std::vector<uint8_t> raw(pixels * bpp);
  if (!rle) {
    if (b.size() - at < raw.size()) throw Error(name, "cannot decode image: TGA pixel data truncated");
    std::memcpy(raw.data(), b.data() + at, raw.size());
  } else {
    size_t done = 0;
    while (done < pixels) {
      if (at >= b.size()) throw Error(name, "cannot decode image: TGA RLE data truncated");
      const uint8_t head = b[at++];
      const size_t n = std::min(size_t(head & 0x7f) + 1, pixels - done);  // runs may not overflow the image
      if (head & 0x80) {
        if (b.size() - at < bpp) throw Error(name, "cannot decode image: TGA RLE data truncated");
        for (size_t i = 0; i < n; ++i) std::memcpy(&raw[(done + i) * bpp], &b[at], bpp);
        at += bpp;
      } else {
        if (b.size() - at < n * bpp) throw Error(name, "cannot decode image: TGA RLE data truncated");
        std::memcpy(&raw[done * bpp], &b[at], n * bpp);
        at += n * bpp;
      }
      done += n;
    }
  }

  Image img = make_image(width, height, int(bpp), PixelType::u8, ColorSpace::srgb);
  const bool top = desc & 0x20, right_to_left = desc & 0x10;
  for (int y = 0; y < height; ++y) {
    const uint8_t* src = &raw[size_t(top ? y : height - 1 - y) * size_t(width) * bpp];
    uint8_t* dst = img.row<uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      const uint8_t* p = src + size_t(right_to_left ? width - 1 - x : x) * bpp;
      uint8_t* q = dst + size_t(x) * bpp;
      if (bpp == 1) {
        q[0] = p[0];
      } else {
        q[0] = p[2]; q[1] = p[1]; q[2] = p[0];
        if (bpp == 4) q[3] = p[3];
      }
    }
  }
  return img;
}

std::vector<uint8_t> encode_tga(const Image& img) {
  if (img.type != PixelType::u8) throw Error("TGA cannot store 16-bit or float images");
  if (img.width > 65535 || img.height > 65535) throw Error("TGA cannot store images over 65535 pixels wide or high");
  const int out_ch = img.channels == 1 ? 1 : (img.channels == 3 ? 3 : 4);  // grey+alpha -> BGRA
  std::vector<uint8_t> out(18, 0);
  out[2] = out_ch == 1 ? 3 : 2;
  out[12] = uint8_t(img.width); out[13] = uint8_t(img.width >> 8);
  out[14] = uint8_t(img.height); out[15] = uint8_t(img.height >> 8);
  out[16] = uint8_t(out_ch * 8);
  out[17] = uint8_t(0x20 | (out_ch == 4 ? 8 : 0));  // top-left origin, alpha bits
  out.reserve(18 + size_t(img.width) * size_t(img.height) * size_t(out_ch));
  for (int y = 0; y < img.height; ++y) {
    const uint8_t* p = img.row<uint8_t>(y);
    for (int x = 0; x < img.width; ++x, p += img.channels) {
      switch (img.channels) {
        case 1: out.push_back(p[0]); break;
        case 2: out.insert(out.end(), {p[0], p[0], p[0], p[1]}); break;
        case 3: out.insert(out.end(), {p[2], p[1], p[0]}); break;
        default: out.insert(out.end(), {p[2], p[1], p[0], p[3]}); break;
      }
    }
  }
  return out;
}

}  // namespace texforge::io::detail
