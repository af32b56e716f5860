// WebP (libwebp): the only file that includes it. Encoding for texforge optimize's textures
// (EXT_texture_webp), decoding for every reader of images (a GLB texforge optimize wrote).
#include <webp/decode.h>
#include <webp/encode.h>

#include <algorithm>

#include "core/error.hpp"
#include "io/image_codecs.hpp"
#include "io/image_header.hpp"
#include "io/io.hpp"

namespace texforge::io {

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
  // The advanced API: method 6 (slowest, smallest) at the same quality.
  WebPConfig config;
  if (!WebPConfigPreset(&config, WEBP_PRESET_DEFAULT, float(std::clamp(quality, 1, 100)))) throw Error("libwebp version mismatch");
  config.method = 6;
  if (lossless) {
    config.lossless = 1;
    config.quality = 90;  // effort, for lossless
  }
  WebPPicture pic;
  if (!WebPPictureInit(&pic)) throw Error("libwebp version mismatch");
  pic.width = img.width;
  pic.height = img.height;
  pic.use_argb = lossless ? 1 : 0;
  const int stride = img.width * out_ch;
  const int ok = alpha ? WebPPictureImportRGBA(&pic, px.data(), stride) : WebPPictureImportRGB(&pic, px.data(), stride);
  WebPMemoryWriter writer;
  WebPMemoryWriterInit(&writer);
  pic.writer = WebPMemoryWrite;
  pic.custom_ptr = &writer;
  const bool encoded = ok && WebPEncode(&config, &pic);
  WebPPictureFree(&pic);
  if (!encoded) {
    WebPMemoryWriterClear(&writer);
    throw Error("libwebp could not encode a " + std::to_string(img.width) + "x" + std::to_string(img.height) + " image");
  }
  uint8_t* out = writer.mem;
  const size_t n = writer.size;
  std::vector<uint8_t> bytes(out, out + n);
  WebPMemoryWriterClear(&writer);
  return bytes;
}

namespace detail {

ImageHeader webp_header(const std::vector<uint8_t>& bytes, const std::string& name) {
  WebPBitstreamFeatures f;
  if (WebPGetFeatures(bytes.data(), bytes.size(), &f) != VP8_STATUS_OK) throw Error(name, "cannot decode image: corrupt WebP header");
  ImageHeader h;
  h.container = ImageContainer::webp;
  h.width = uint64_t(std::max(f.width, 0));
  h.height = uint64_t(std::max(f.height, 0));
  return h;
}

Image decode_webp(const std::vector<uint8_t>& bytes, const std::string& name) {
  WebPBitstreamFeatures f;
  if (WebPGetFeatures(bytes.data(), bytes.size(), &f) != VP8_STATUS_OK) throw Error(name, "cannot decode image: corrupt WebP header");
  if (f.width <= 0 || f.height <= 0) throw Error(name, "cannot decode image: WebP of zero size");
  const int ch = f.has_alpha ? 4 : 3;
  Image img = make_image(f.width, f.height, ch, PixelType::u8, ColorSpace::srgb);
  const int stride = f.width * ch;
  const uint8_t* ok = f.has_alpha ? WebPDecodeRGBAInto(bytes.data(), bytes.size(), img.data.data(), img.data.size(), stride)
                                  : WebPDecodeRGBInto(bytes.data(), bytes.size(), img.data.data(), img.data.size(), stride);
  if (!ok) throw Error(name, "cannot decode image: corrupt WebP data");
  return img;
}

}  // namespace detail

}  // namespace texforge::io
