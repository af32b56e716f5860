#include "io/image_header.hpp"

#include <algorithm>
#include <cstring>

#include "core/error.hpp"

namespace texforge::io::detail {
namespace {

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }
uint16_t be16(const uint8_t* p) { return uint16_t(p[0] << 8 | p[1]); }
uint32_t le32(const uint8_t* p) { return uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0]; }
uint16_t le16(const uint8_t* p) { return uint16_t(p[1] << 8 | p[0]); }

Error cut(const std::string& name, const char* what) {
  return Error(name, std::string("cannot decode image: ") + what + " header truncated");
}

ImageHeader png(const std::vector<uint8_t>& b, const std::string& name) {
  // Signature (8), IHDR length (4) + type (4), width (4), height (4).
  if (b.size() < 24 || std::memcmp(b.data() + 12, "IHDR", 4) != 0) throw cut(name, "PNG");
  return {ImageContainer::png, be32(b.data() + 16), be32(b.data() + 20)};
}

ImageHeader jpeg(const std::vector<uint8_t>& b, const std::string& name) {
  // Walk the marker segments up to the first start-of-frame (SOF0..SOF15 except DHT/JPG/DAC).
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xff) throw Error(name, "cannot decode image: bad JPEG marker");
    const uint8_t marker = b[i + 1];
    if (marker == 0xff) { ++i; continue; }  // fill byte
    if (marker == 0xd8 || (marker >= 0xd0 && marker <= 0xd7) || marker == 0x01) { i += 2; continue; }
    const size_t len = be16(b.data() + i + 2);
    if (len < 2) throw Error(name, "cannot decode image: bad JPEG segment length");
    const bool sof = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (sof) {
      if (i + 9 > b.size()) break;
      return {ImageContainer::jpeg, be16(b.data() + i + 7), be16(b.data() + i + 5)};
    }
    if (marker == 0xda || marker == 0xd9) break;  // scan data before any frame header
    i += 2 + len;
  }
  throw cut(name, "JPEG frame");
}

ImageHeader bmp(const std::vector<uint8_t>& b, const std::string& name) {
  if (b.size() < 26) throw cut(name, "BMP");
  const uint32_t info_size = le32(b.data() + 14);
  ImageHeader h{ImageContainer::bmp};
  if (info_size == 12) {  // OS/2 BITMAPCOREHEADER: 16-bit sizes
    h.width = le16(b.data() + 18);
    h.height = le16(b.data() + 20);
    h.bits_per_pixel = le16(b.data() + 24);
    h.uncompressed = true;
    return h;
  }
  if (b.size() < 34) throw cut(name, "BMP");
  const auto w = int32_t(le32(b.data() + 18)), ht = int32_t(le32(b.data() + 22));
  h.width = uint64_t(w < 0 ? -int64_t(w) : w);
  h.height = uint64_t(ht < 0 ? -int64_t(ht) : ht);  // negative height = top-down rows
  h.bits_per_pixel = le16(b.data() + 28);
  const uint32_t compression = le32(b.data() + 30);
  h.uncompressed = compression == 0 || compression == 3;  // BI_RGB, BI_BITFIELDS
  return h;
}

ImageHeader tiff(const std::vector<uint8_t>& b, const std::string& name) {
  const bool le = b[0] == 'I';
  auto u16 = [&](size_t o) { return le ? le16(b.data() + o) : be16(b.data() + o); };
  auto u32 = [&](size_t o) { return le ? le32(b.data() + o) : be32(b.data() + o); };
  if (b.size() < 8) throw cut(name, "TIFF");
  const size_t ifd = u32(4);
  if (ifd + 2 > b.size()) throw cut(name, "TIFF directory");
  const size_t n = u16(ifd);
  if (ifd + 2 + 12 * n > b.size()) throw cut(name, "TIFF directory");
  ImageHeader h{ImageContainer::tiff};
  for (size_t k = 0; k < n; ++k) {
    const size_t e = ifd + 2 + 12 * k;
    const uint16_t tag = u16(e), type = u16(e + 2);
    const uint32_t value = type == 3 ? u16(e + 8) : u32(e + 8);  // SHORT or LONG
    if (tag == 256) h.width = value;
    if (tag == 257) h.height = value;
  }
  if (h.width == 0 || h.height == 0) throw Error(name, "cannot decode image: TIFF without image size");
  return h;
}

ImageHeader exr(const std::vector<uint8_t>& b, const std::string& name) {
  // Attributes after the 8-byte magic + version: name\0 type\0 int32 size, value; "" ends them.
  size_t i = 8;
  while (i < b.size() && b[i] != 0) {
    const size_t name_end = size_t(std::find(b.begin() + long(i), b.end(), uint8_t(0)) - b.begin());
    const size_t type_end = name_end + 1 >= b.size() ? b.size()
                                                       : size_t(std::find(b.begin() + long(name_end + 1), b.end(), uint8_t(0)) - b.begin());
    if (type_end + 5 > b.size()) break;
    const uint32_t size = le32(b.data() + type_end + 1);
    const size_t value = type_end + 5;
    if (size > b.size() - value) break;
    const std::string attr(reinterpret_cast<const char*>(b.data() + i), name_end - i);
    if (attr == "dataWindow" && size == 16) {
      const auto x0 = int32_t(le32(b.data() + value)), y0 = int32_t(le32(b.data() + value + 4));
      const auto x1 = int32_t(le32(b.data() + value + 8)), y1 = int32_t(le32(b.data() + value + 12));
      if (x1 < x0 || y1 < y0) throw Error(name, "cannot decode image: empty EXR data window");
      return {ImageContainer::exr, uint64_t(int64_t(x1) - x0 + 1), uint64_t(int64_t(y1) - y0 + 1)};
    }
    i = value + size;
  }
  throw cut(name, "EXR");
}

}  // namespace

ImageHeader read_image_header(const std::vector<uint8_t>& b, const std::string& name) {
  static const uint8_t png_magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= 8 && std::memcmp(b.data(), png_magic, 8) == 0) return png(b, name);
  if (b.size() >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff) return jpeg(b, name);
  if (b.size() >= 2 && b[0] == 'B' && b[1] == 'M') return bmp(b, name);
  if (b.size() >= 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) || (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42)))
    return tiff(b, name);
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0) return webp_header(b, name);
  if (b.size() >= 4 && b[0] == 0x76 && b[1] == 0x2f && b[2] == 0x31 && b[3] == 0x01) return exr(b, name);
  return {};
}

void check_image_budget(const ImageHeader& h, size_t file_size, const std::string& name) {
  const uint64_t pixels = h.width * h.height;
  if (h.width == 0 || h.height == 0) throw Error(name, "cannot decode image: zero width or height");
  if (h.width > (1u << 20) || h.height > (1u << 20) || pixels > (uint64_t(1) << 28)) {
    throw Error(name, "cannot decode image: declared size " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                          " is over the 2^28-pixel limit");
  }
  if (h.container == ImageContainer::bmp && h.uncompressed) {
    const uint64_t row = (h.width * std::max<uint32_t>(h.bits_per_pixel, 1) + 31) / 32 * 4;
    if (row * h.height > file_size) {
      throw Error(name, "cannot decode image: BMP declares " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                            " pixels but holds only " + std::to_string(file_size) + " bytes");
    }
    return;
  }
  // Compressed data: deflate (PNG, TIFF, EXR zip) expands at most ~1032:1, JPEG's entropy coding
  // has a similar bound. Up to 64 MiB of pixels is always allowed.
  const uint64_t decoded = pixels * 4;
  if (decoded > (uint64_t(64) << 20) && decoded > uint64_t(file_size) * 1100) {
    throw Error(name, "cannot decode image: declared size " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                          " is impossible for a file of " + std::to_string(file_size) + " bytes");
  }
}

}  // namespace texforge::io::detail
