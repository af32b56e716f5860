// Image: a plain pixel buffer with an explicit storage type and colour space.
// Channels are interleaved in RGB(A) order (never BGR), row 0 is the top row.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace texforge {

enum class PixelType : uint8_t { u8, u16, f32 };
enum class ColorSpace : uint8_t { srgb, linear };

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;  // 1 (grey), 2 (grey+alpha), 3 (RGB) or 4 (RGBA)
  PixelType type = PixelType::u8;
  ColorSpace color_space = ColorSpace::srgb;
  std::vector<uint8_t> data;  // width * height * channels * bytes_per_channel(type)

  bool empty() const { return width == 0 || height == 0; }
  size_t row_bytes() const;
  template <typename T> T* row(int y) { return reinterpret_cast<T*>(data.data() + row_bytes() * size_t(y)); }
  template <typename T> const T* row(int y) const {
    return reinterpret_cast<const T*>(data.data() + row_bytes() * size_t(y));
  }
};

size_t bytes_per_channel(PixelType type);

// A zero-filled image. Throws texforge::Error for non-positive sizes, a channel count outside 1..4
// or a size over 2^31 bytes.
Image make_image(int width, int height, int channels, PixelType type, ColorSpace color_space);

// sRGB transfer functions (IEC 61966-2-1), on values in [0, 1].
float srgb_to_linear(float c);
float linear_to_srgb(float c);

}  // namespace texforge
