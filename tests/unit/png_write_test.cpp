// The PNG writer (io/image_png_write.cpp): parallel strips joined into one zlib stream, every row
// Paeth-filtered. Decoded by libpng (io::decode_image) and checked value for value; the file's
// own structure (chunk CRCs, zlib header, Adler-32) is checked with zlib directly.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <random>

#include "core/error.hpp"
#include "io/image_codecs.hpp"
#include "io/io.hpp"

namespace texforge {
namespace {

// Smooth gradients with noisy patches and hard edges: every Paeth branch and long runs.
Image test_image(int w, int h, int channels, PixelType type, uint32_t seed) {
  Image img = make_image(w, h, channels, type, ColorSpace::srgb);
  std::mt19937 rng(seed);
  const int top = type == PixelType::u16 ? 65535 : 255;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        int v = (x * (3 + c) + y * 5) % (top + 1);
        if ((x / 7 + y / 5) % 3 == 0) v = int(rng() % uint32_t(top + 1));
        if (x > w / 2 && y > h / 2) v = top;
        const size_t i = (size_t(y) * size_t(w) + size_t(x)) * size_t(channels) + size_t(c);
        if (type == PixelType::u8) img.data[i] = uint8_t(v);
        else reinterpret_cast<uint16_t*>(img.data.data())[i] = uint16_t(v);
      }
  return img;
}

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

// Walks the chunks (checking each CRC) and inflates the IDAT stream with zlib (which checks the
// Adler-32); returns the scanlines.
std::vector<uint8_t> inflate_idat(const std::vector<uint8_t>& png) {
  EXPECT_EQ(std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8), 0);
  std::vector<uint8_t> z;
  size_t at = 8;
  bool end = false;
  while (at + 12 <= png.size()) {
    const uint32_t n = be32(&png[at]);
    const uint8_t* type = &png[at + 4];
    EXPECT_EQ(be32(&png[at + 8 + n]), uint32_t(crc32(0L, type, n + 4))) << std::string(type, type + 4);
    if (std::memcmp(type, "IDAT", 4) == 0) z.insert(z.end(), type + 4, type + 4 + n);
    end = std::memcmp(type, "IEND", 4) == 0;
    at += 12 + n;
  }
  EXPECT_TRUE(end);
  EXPECT_EQ(at, png.size());
  EXPECT_EQ((z[0] * 256 + z[1]) % 31, 0);  // a valid zlib header
  // Scanline bytes from IHDR (+1 so that a longer stream shows as a size mismatch, not a clip).
  const uint32_t w = be32(&png[16]), h = be32(&png[20]);
  const size_t ch = png[25] == 0 ? 1 : png[25] == 4 ? 2 : png[25] == 2 ? 3 : 4;
  std::vector<uint8_t> raw(size_t(h) * (1 + size_t(w) * ch * (png[24] / 8)) + 1);
  uLongf len = uLongf(raw.size());
  EXPECT_EQ(uncompress(raw.data(), &len, z.data(), uLong(z.size())), Z_OK);
  raw.resize(len);
  return raw;
}

TEST(PngWrite, RoundTripsEveryLayoutWithManyStrips) {
  for (PixelType type : {PixelType::u8, PixelType::u16})
    for (int ch = 1; ch <= 4; ++ch)
      for (size_t strip : {size_t(1), size_t(700), size_t(256) << 10}) {
        SCOPED_TRACE(std::to_string(ch) + " channels, " + (type == PixelType::u8 ? "8" : "16") + "-bit, strip " +
                     std::to_string(strip));
        const Image in = test_image(37, 29, ch, type, uint32_t(ch * 7 + int(strip)));
        const std::vector<uint8_t> png = io::detail::encode_png(in, strip);
        const Image out = io::decode_image(png, "t.png");
        const int want_ch = ch == 2 ? 4 : ch;  // grey+alpha is written as RGBA
        ASSERT_EQ(out.channels, want_ch);
        ASSERT_EQ(out.type, type);
        ASSERT_EQ(out.width, 37);
        ASSERT_EQ(out.height, 29);
        const size_t bpc = type == PixelType::u16 ? 2 : 1;
        const std::vector<uint8_t> raw = inflate_idat(png);
        EXPECT_EQ(raw.size(), size_t(29) * (1 + 37 * size_t(want_ch) * bpc));
        for (int y = 0; y < 29; ++y) EXPECT_EQ(raw[size_t(y) * (1 + 37 * want_ch * bpc)], 4) << "row " << y;
        for (int y = 0; y < 29; ++y)
          for (int x = 0; x < 37; ++x)
            for (int c = 0; c < want_ch; ++c) {
              const int src_c = ch == 2 ? (c < 3 ? 0 : 1) : c;
              const size_t si = (size_t(y) * 37 + size_t(x)) * size_t(ch) + size_t(src_c);
              const size_t oi = (size_t(y) * 37 + size_t(x)) * size_t(want_ch) + size_t(c);
              const int a = type == PixelType::u8 ? in.data[si] : reinterpret_cast<const uint16_t*>(in.data.data())[si];
              const int b = type == PixelType::u8 ? out.data[oi] : reinterpret_cast<const uint16_t*>(out.data.data())[oi];
              ASSERT_EQ(a, b) << x << "," << y << " channel " << c;
            }
      }
}

TEST(PngWrite, StripsDoNotChangeThePixelsAndTheBytesAreDeterministic) {
  const Image in = test_image(300, 200, 3, PixelType::u8, 5);
  const std::vector<uint8_t> one = io::detail::encode_png(in, size_t(1) << 30), many = io::detail::encode_png(in, 1000);
  EXPECT_EQ(inflate_idat(one), inflate_idat(many));
  EXPECT_EQ(io::detail::encode_png(in, 1000), many);
  EXPECT_EQ(io::encode_image(in, "png"), io::detail::encode_png(in));
}

TEST(PngWrite, TinyImages) {
  for (int w : {1, 2})
    for (int h : {1, 3}) {
      const Image in = test_image(w, h, 3, PixelType::u8, uint32_t(w * h));
      const Image out = io::decode_image(io::detail::encode_png(in, 1), "tiny.png");
      EXPECT_EQ(out.data, in.data) << w << "x" << h;
    }
}

}  // namespace
}  // namespace texforge
