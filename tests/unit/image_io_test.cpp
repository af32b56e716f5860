#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

// A test pattern whose channels all differ, so a BGR/RGB swap or a row flip shows.
Image pattern(int w, int h, int channels, PixelType type) {
  Image img = make_image(w, h, channels, type, type == PixelType::f32 ? ColorSpace::linear : ColorSpace::srgb);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        const size_t i = (size_t(y) * size_t(w) + size_t(x)) * size_t(channels) + size_t(c);
        const int v = (x * 37 + y * 91 + c * 53) % 256;
        switch (type) {
          case PixelType::u8: img.data[i] = uint8_t(v); break;
          case PixelType::u16: reinterpret_cast<uint16_t*>(img.data.data())[i] = uint16_t(v * 257 + c + 1); break;
          case PixelType::f32: reinterpret_cast<float*>(img.data.data())[i] = float(v) / 7.f - 3.25f + float(c) * 1e-3f; break;
        }
      }
  return img;
}

void expect_same(const Image& a, const Image& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.channels, b.channels);
  ASSERT_EQ(a.type, b.type);
  EXPECT_EQ(a.color_space, b.color_space);
  EXPECT_TRUE(a.data == b.data);
}

struct Case {
  const char* ext;
  int channels;
  PixelType type;
};

// Readable parameter text in test listings (instead of a byte dump).
void PrintTo(const Case& c, std::ostream* os) { *os << c.ext << ", " << c.channels << " channels"; }

class ImageRoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(ImageRoundTrip, LosslessFormatsAreExact) {
  const Case c = GetParam();
  const Image in = pattern(13, 7, c.channels, c.type);
  const std::string path = (test::temp_dir("img") / (std::string("t.") + c.ext)).string();
  io::write_image(in, path);
  const Image out = io::read_image(path);
  expect_same(in, out);
  // Memory and file paths agree.
  expect_same(in, io::decode_image(io::encode_image(in, c.ext), std::string("m.") + c.ext));
}

INSTANTIATE_TEST_SUITE_P(
    Formats, ImageRoundTrip,
    ::testing::Values(Case{"png", 1, PixelType::u8}, Case{"png", 3, PixelType::u8}, Case{"png", 4, PixelType::u8},
                      Case{"png", 1, PixelType::u16}, Case{"png", 3, PixelType::u16}, Case{"png", 4, PixelType::u16},
                      Case{"bmp", 3, PixelType::u8}, Case{"bmp", 1, PixelType::u8},
                      Case{"tga", 1, PixelType::u8}, Case{"tga", 3, PixelType::u8}, Case{"tga", 4, PixelType::u8},
                      Case{"tiff", 3, PixelType::u8}, Case{"tiff", 4, PixelType::u16}, Case{"tiff", 1, PixelType::u16},
                      Case{"tiff", 3, PixelType::f32},
                      Case{"exr", 1, PixelType::f32}, Case{"exr", 3, PixelType::f32}, Case{"exr", 4, PixelType::f32}),
    [](const auto& info) {
      const char* t = info.param.type == PixelType::u8 ? "u8" : (info.param.type == PixelType::u16 ? "u16" : "f32");
      return std::string(info.param.ext) + "_" + std::to_string(info.param.channels) + "_" + t;
    });

TEST(ImageIo, JpegIsCloseAndRgbOrdered) {
  Image in = make_image(16, 16, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < in.data.size(); i += 3) {
    in.data[i] = 250;      // red
    in.data[i + 1] = 20;
    in.data[i + 2] = 10;
  }
  const Image out = io::decode_image(io::encode_image(in, "jpg"), "t.jpg");
  ASSERT_EQ(out.channels, 3);
  EXPECT_NEAR(out.data[0], 250, 6);
  EXPECT_NEAR(out.data[1], 20, 6);
  EXPECT_NEAR(out.data[2], 10, 6);
  // JPEG has no alpha: RGBA input loses it.
  Image rgba = make_image(8, 8, 4, PixelType::u8, ColorSpace::srgb);
  EXPECT_EQ(io::decode_image(io::encode_image(rgba, ".JPEG"), "t.jpg").channels, 3);
}

TEST(ImageIo, ChannelOrderInTheFileIsRgb) {
  // A red pixel must be red for other software: check the PNG's first pixel through TGA's raw
  // BGR layout and the decoded RGB order of a PNG.
  Image red = make_image(1, 1, 3, PixelType::u8, ColorSpace::srgb);
  red.data = {255, 0, 0};
  const std::vector<uint8_t> tga = io::encode_image(red, "tga");
  ASSERT_EQ(tga.size(), 18u + 3u);
  EXPECT_EQ(tga[18], 0);    // B
  EXPECT_EQ(tga[20], 255);  // R
  const Image png = io::decode_image(io::encode_image(red, "png"), "r.png");
  EXPECT_EQ(png.data, (std::vector<uint8_t>{255, 0, 0}));
}

TEST(ImageIo, SixteenBitValuesSurvive) {
  Image in = make_image(2, 1, 1, PixelType::u16, ColorSpace::srgb);
  const uint16_t v[2] = {1, 65534};
  std::memcpy(in.data.data(), v, 4);
  const Image out = io::decode_image(io::encode_image(in, "png"), "s.png");
  ASSERT_EQ(out.type, PixelType::u16);
  EXPECT_EQ(out.row<uint16_t>(0)[0], 1);
  EXPECT_EQ(out.row<uint16_t>(0)[1], 65534);
  EXPECT_EQ(out.color_space, ColorSpace::srgb);
}

TEST(ImageIo, ExrFloatsExactAndLinear) {
  Image in = make_image(3, 2, 3, PixelType::f32, ColorSpace::linear);
  const float values[18] = {0.f, 1.f, -2.5f, 1e-7f, 65504.f, 3.14159265f, 1e20f, -0.f, 0.1f,
                            7.f, 8.f, 9.f, 1.f / 3.f, 2.f / 3.f, 123456.789f, -1e-30f, 42.f, 0.5f};
  std::memcpy(in.data.data(), values, sizeof values);
  const Image out = io::decode_image(io::encode_image(in, "exr"), "f.exr");
  ASSERT_EQ(out.type, PixelType::f32);
  EXPECT_EQ(out.color_space, ColorSpace::linear);
  EXPECT_EQ(std::memcmp(out.data.data(), values, sizeof values), 0);
}

TEST(ImageIo, TgaRleAndBottomLeftOrigin) {
  // 3x2 RLE true-colour, bottom-left origin (descriptor 0): bottom row first in the file.
  // Bottom row: run of 3 blue pixels; top row: raw packet red, green, white.
  std::vector<uint8_t> f = {0, 0, 10, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3, 0, 2, 0, 24, 0};
  f.insert(f.end(), {0x82, 255, 0, 0});                                   // 3 x BGR(255,0,0) = blue
  f.insert(f.end(), {0x02, 0, 0, 255, 0, 255, 0, 255, 255, 255});         // red, green, white
  const Image img = io::decode_image(f, "rle.tga");
  ASSERT_EQ(img.width, 3);
  ASSERT_EQ(img.height, 2);
  EXPECT_EQ(std::vector<uint8_t>(img.data.begin(), img.data.begin() + 9),
            (std::vector<uint8_t>{255, 0, 0, 0, 255, 0, 255, 255, 255}));  // top row
  EXPECT_EQ(std::vector<uint8_t>(img.data.begin() + 9, img.data.end()),
            (std::vector<uint8_t>{0, 0, 255, 0, 0, 255, 0, 0, 255}));
  // Truncated RLE data is an error, not a read past the end.
  f.resize(f.size() - 3);
  EXPECT_THROW(io::decode_image(f, "rle.tga"), Error);
}

TEST(ImageIo, DeclaredSizesBeyondTheBytesAreRefusedBeforeDecoding) {
  auto message = [](const std::vector<uint8_t>& bytes, const std::string& name) {
    return test::error_of([&] { io::decode_image(bytes, name); });
  };
  // A BMP header claiming 10000 x 10000 24-bit pixels in 58 bytes.
  std::vector<uint8_t> bmp(58, 0);
  bmp[0] = 'B', bmp[1] = 'M', bmp[14] = 40;
  auto put32 = [&](size_t at, uint32_t v) { for (int k = 0; k < 4; ++k) bmp[at + k] = uint8_t(v >> (8 * k)); };
  put32(18, 10000), put32(22, 10000), bmp[26] = 1, bmp[28] = 24;
  EXPECT_EQ(message(bmp, "bomb.bmp"), "bomb.bmp: cannot decode image: BMP declares 10000x10000 pixels but holds only 58 bytes");
  // A real PNG whose IHDR is patched to 60000 x 60000.
  std::vector<uint8_t> png = io::encode_image(pattern(8, 8, 3, PixelType::u8), "png");
  for (size_t at : {16u, 20u}) png[at] = 0, png[at + 1] = 0, png[at + 2] = 0xea, png[at + 3] = 0x60;
  EXPECT_EQ(message(png, "big.png"), "big.png: cannot decode image: declared size 60000x60000 is over the 2^28-pixel limit");
  for (size_t at : {16u, 20u}) png[at + 2] = 0x27, png[at + 3] = 0x10;  // 10000 x 10000
  EXPECT_EQ(message(png, "big.png"),
            "big.png: cannot decode image: declared size 10000x10000 is impossible for a file of " + std::to_string(png.size()) + " bytes");
}

TEST(ImageIo, PngColourProfileWarningsDoNotReachStderr) {
  // spot_texture.png carries an iCCP chunk that libpng warns about on stderr; texforge drops the
  // chunk (it tags 8-bit images sRGB anyway), so a CLI error stays the only stderr line.
  const std::string path = std::string(TEXFORGE_SOURCE_DIR) + "/data/spot/spot_texture.png";
  testing::internal::CaptureStderr();
  const Image img = io::read_image(path);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(img.width, 1024);
}

TEST(ImageIo, GarbageAndUnsupportedAreErrors) {
  std::mt19937 rng(3);
  std::vector<uint8_t> junk(300);
  for (uint8_t& b : junk) b = uint8_t(rng());
  auto message = [](auto&& f) {
    return test::error_of([&] { f(); });
  };
  EXPECT_EQ(message([&] { io::decode_image(junk, "junk.png"); }),
            "junk.png: cannot decode image: not a PNG, JPEG, WebP, BMP, TIFF, EXR or TGA file");
  EXPECT_EQ(message([&] { io::decode_image({}, "e.png"); }), "e.png: cannot decode image: empty file");
  EXPECT_NE(message([&] { io::decode_image(junk, "junk.tga"); }), "no error");
  // A valid PNG cut in half.
  std::vector<uint8_t> png = io::encode_image(pattern(32, 32, 3, PixelType::u8), "png");
  png.resize(png.size() / 2);
  EXPECT_EQ(message([&] { io::decode_image(png, "half.png"); }), "half.png: cannot decode image: truncated PNG");
  std::vector<uint8_t> jpg = io::encode_image(pattern(32, 32, 3, PixelType::u8), "jpg");
  jpg.resize(jpg.size() / 3);
  message([&] { io::decode_image(jpg, "third.jpg"); });  // libjpeg may pad a cut JPEG: no crash is the point

  const Image img = pattern(4, 4, 3, PixelType::u8);
  const std::string dir = test::temp_dir("img-err").string();
  EXPECT_EQ(message([&] { io::write_image(img, dir + "/x.xyz"); }), dir + "/x.xyz: unsupported image extension .xyz");
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.xyz"));
  EXPECT_EQ(message([&] { io::encode_image(pattern(4, 4, 3, PixelType::u16), "jpg"); }), "JPEG cannot store 16-bit images");
  EXPECT_EQ(message([&] { io::encode_image(img, "exr"); }), "OpenEXR cannot store 8-bit images");
  EXPECT_NE(message([&] { io::read_image(dir + "/missing.png"); }).find("missing.png"), std::string::npos);
}

// Every (format, channels, type) either round-trips with the same size and type or throws a
// texforge::Error: no OpenCV exception or silent conversion escapes.
TEST(ImageIo, EveryCombinationRoundTripsOrThrows) {
  for (const char* ext : {"png", "jpg", "bmp", "tga", "tiff", "exr"})
    for (int ch = 1; ch <= 4; ++ch)
      for (PixelType t : {PixelType::u8, PixelType::u16, PixelType::f32}) {
        const Image in = pattern(5, 3, ch, t);
        std::vector<uint8_t> bytes;
        try {
          bytes = io::encode_image(in, ext);
        } catch (const Error&) {
          continue;
        }
        const Image out = io::decode_image(bytes, std::string("x.") + ext);
        SCOPED_TRACE(std::string(ext) + " " + std::to_string(ch));
        EXPECT_EQ(out.width, 5);
        EXPECT_EQ(out.height, 3);
        EXPECT_EQ(out.type, t);
        const bool no_alpha = std::string(ext) == "jpg" || std::string(ext) == "bmp";
        EXPECT_EQ(out.channels, no_alpha ? (ch == 4 ? 3 : (ch == 2 ? 1 : ch)) : (ch == 2 ? 4 : ch));
      }
}

TEST(ImageIo, GreyAlphaIsWrittenAsRgba) {
  Image ga = make_image(2, 2, 2, PixelType::u8, ColorSpace::srgb);
  ga.data = {10, 200, 20, 100, 30, 0, 40, 255};
  const Image out = io::decode_image(io::encode_image(ga, "png"), "ga.png");
  ASSERT_EQ(out.channels, 4);
  EXPECT_EQ(std::vector<uint8_t>(out.data.begin(), out.data.begin() + 8), (std::vector<uint8_t>{10, 10, 10, 200, 20, 20, 20, 100}));
}

TEST(ImageIo, ReadsTheBundledTexture) {
  const std::string path = std::string(TEXFORGE_SOURCE_DIR) + "/data/spot/spot_texture.png";
  const Image img = io::read_image(path);
  EXPECT_GT(img.width, 0);
  EXPECT_EQ(img.type, PixelType::u8);
  EXPECT_EQ(img.color_space, ColorSpace::srgb);
}

}  // namespace
}  // namespace texforge
