// BMP: read with stb_image (Debian's libstb: 1/4/8-bit palette, 16/24/32-bit, bit fields; RLE is
// not supported and is reported as such), written by us as 8-bit grey palette or 24-bit BGR,
// bottom-up, uncompressed. A palette image whose palette is all grey reads as 1 channel, so grey
// round-trips; a 32-bit BMP with alpha reads as RGBA.
#include <algorithm>
#include <cstdint>
#include <cstring>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

extern "C" {
// From stb_image.h (libstb.so), declared here so the header's implementation never compiles into
// texforge (tinygltf already includes it for its own use).
unsigned char* stbi_load_from_memory(const unsigned char* buffer, int len, int* x, int* y, int* channels_in_file, int desired_channels);
void stbi_image_free(void* retval_from_stbi_load);
const char* stbi_failure_reason(void);
}

namespace texforge::io::detail {
namespace {

uint32_t le32(const std::vector<uint8_t>& b, size_t at) {
  return at + 4 <= b.size() ? uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 | uint32_t(b[at + 3]) << 24 : 0;
}
uint16_t le16(const std::vector<uint8_t>& b, size_t at) { return at + 2 <= b.size() ? uint16_t(b[at] | b[at + 1] << 8) : 0; }

// True when the file is a palette BMP whose palette entries are all grey (R = G = B).
bool grey_palette(const std::vector<uint8_t>& b) {
  const uint32_t info_size = le32(b, 14);
  const uint16_t bits = le16(b, 28);
  if (bits > 8 || info_size < 40) return false;
  uint32_t colours = le32(b, 46);
  if (colours == 0 || colours > (1u << bits)) colours = 1u << bits;
  const size_t at = 14 + size_t(info_size);
  if (at + size_t(colours) * 4 > b.size()) return false;
  for (uint32_t i = 0; i < colours; ++i) {
    const uint8_t* p = &b[at + size_t(i) * 4];  // B G R reserved
    if (p[0] != p[1] || p[1] != p[2]) return false;
  }
  return true;
}

void put(std::vector<uint8_t>& o, size_t at, uint32_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) o[at + size_t(i)] = uint8_t(v >> (8 * i));
}

}  // namespace

Image decode_bmp(const std::vector<uint8_t>& bytes, const std::string& name) {
  const uint32_t compression = le32(bytes, 30);
  if (compression == 1 || compression == 2) throw Error(name, "cannot decode image: RLE-compressed BMP is not supported");
  int w = 0, h = 0, in_file = 0;
  unsigned char* px = stbi_load_from_memory(bytes.data(), int(std::min<size_t>(bytes.size(), INT32_MAX)), &w, &h, &in_file, 0);
  if (!px) throw Error(name, std::string("cannot decode image: ") + stbi_failure_reason());
  const int got = in_file;  // with desired_channels 0, stb returns the file's channel count
  const bool grey = got == 3 && grey_palette(bytes);
  Image img = make_image(w, h, grey ? 1 : got, PixelType::u8, ColorSpace::srgb);
  const size_t n = size_t(w) * size_t(h);
  if (grey) {
    for (size_t i = 0; i < n; ++i) img.data[i] = px[i * 3];
  } else {
    std::memcpy(img.data.data(), px, n * size_t(got));
  }
  stbi_image_free(px);
  return img;
}

std::vector<uint8_t> encode_bmp(const Image& img) {
  const bool grey = img.channels <= 2;
  const int ch = grey ? 1 : 3;
  const size_t stride = (size_t(img.width) * size_t(ch) + 3) & ~size_t(3);
  const uint32_t palette = grey ? 256 * 4 : 0, offset = 14 + 40 + palette;
  const size_t size = offset + stride * size_t(img.height);
  if (size > 0xffffffffu) throw Error("BMP cannot store an image this large");
  std::vector<uint8_t> o(size, 0);
  o[0] = 'B';
  o[1] = 'M';
  put(o, 2, uint32_t(size), 4);
  put(o, 10, offset, 4);
  put(o, 14, 40, 4);  // BITMAPINFOHEADER
  put(o, 18, uint32_t(img.width), 4);
  put(o, 22, uint32_t(img.height), 4);  // positive height: rows bottom-up
  put(o, 26, 1, 2);
  put(o, 28, uint32_t(ch * 8), 2);
  put(o, 34, uint32_t(stride * size_t(img.height)), 4);  // BI_RGB (0) at 30
  put(o, 38, 2835, 4);  // 72 dpi
  put(o, 42, 2835, 4);
  put(o, 46, grey ? 256 : 0, 4);
  for (uint32_t i = 0; grey && i < 256; ++i) put(o, 54 + size_t(i) * 4, i | i << 8 | i << 16, 4);
  for (int y = 0; y < img.height; ++y) {
    uint8_t* row = o.data() + offset + stride * size_t(img.height - 1 - y);
    convert_row(img, y, ch, row);
    if (!grey)
      for (size_t x = 0; x < size_t(img.width); ++x) std::swap(row[x * 3], row[x * 3 + 2]);  // RGB -> BGR
  }
  return o;
}

}  // namespace texforge::io::detail
