// WebP encode/decode: the only file that includes libwebp.
#include <webp/decode.h>
#include <webp/encode.h>

#include <algorithm>

#include "core/error.hpp"
#include "optimize/optimize.hpp"

namespace texforge::optimize {

std::vector<uint8_t> encode_webp(const Image& img, int quality, bool lossless) {
  if (img.empty() || img.type != PixelType::u8 || img.channels < 1 || img.channels > 4)
    throw Error("WebP encoding needs a non-empty 8-bit image");
  if (img.width > WEBP_MAX_DIMENSION || img.height > WEBP_MAX_DIMENSION)
    throw Error("WebP holds at most " + std::to_string(WEBP_MAX_DIMENSION) + " pixels per side");
  const bool alpha = img.channels == 2 || img.channels == 4;
  const int out_ch = alpha ? 4 : 3;
  std::vector<uint8_t> px(size_t(img.width) * size_t(img.height) * size_t(out_ch));
  for (int y = 0; y < img.height; ++y) {
    const uint8_t* s = img.row<uint8_t>(y);
    uint8_t* d = px.data() + size_t(y) * size_t(img.width) * size_t(out_ch);
    for (int x = 0; x < img.width; ++x, s += img.channels, d += out_ch) {
      const bool grey = img.channels <= 2;
      d[0] = s[0];
      d[1] = grey ? s[0] : s[1];
      d[2] = grey ? s[0] : s[2];
      if (alpha) d[3] = s[img.channels - 1];
    }
  }
  uint8_t* out = nullptr;
  const int stride = img.width * out_ch;
  const float q = float(std::clamp(quality, 1, 100));
  size_t n = 0;
  if (lossless) {
    n = alpha ? WebPEncodeLosslessRGBA(px.data(), img.width, img.height, stride, &out)
              : WebPEncodeLosslessRGB(px.data(), img.width, img.height, stride, &out);
  } else {
    n = alpha ? WebPEncodeRGBA(px.data(), img.width, img.height, stride, q, &out)
              : WebPEncodeRGB(px.data(), img.width, img.height, stride, q, &out);
  }
  if (n == 0 || !out) {
    WebPFree(out);
    throw Error("libwebp could not encode a " + std::to_string(img.width) + "x" + std::to_string(img.height) + " image");
  }
  std::vector<uint8_t> bytes(out, out + n);
  WebPFree(out);
  return bytes;
}

Image decode_webp(std::span<const uint8_t> bytes, const std::string& name) {
  WebPBitstreamFeatures f;
  if (WebPGetFeatures(bytes.data(), bytes.size(), &f) != VP8_STATUS_OK) throw Error(name, "not a WebP image");
  const int ch = f.has_alpha ? 4 : 3;
  Image img = make_image(f.width, f.height, ch, PixelType::u8, ColorSpace::srgb);
  const int stride = f.width * ch;
  const uint8_t* ok = f.has_alpha ? WebPDecodeRGBAInto(bytes.data(), bytes.size(), img.data.data(), img.data.size(), stride)
                                  : WebPDecodeRGBInto(bytes.data(), bytes.size(), img.data.data(), img.data.size(), stride);
  if (!ok) throw Error(name, "corrupt WebP image");
  return img;
}

}  // namespace texforge::optimize
