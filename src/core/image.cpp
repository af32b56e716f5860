#include "core/image.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace texforge {

size_t bytes_per_channel(PixelType type) {
  switch (type) {
    case PixelType::u8: return 1;
    case PixelType::u16: return 2;
    case PixelType::f32: return 4;
  }
  return 1;
}

size_t Image::row_bytes() const { return size_t(width) * size_t(channels) * bytes_per_channel(type); }

Image make_image(int width, int height, int channels, PixelType type, ColorSpace color_space) {
  if (width <= 0 || height <= 0) {
    throw Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " is not positive");
  }
  if (channels < 1 || channels > 4) {
    throw Error("image channel count " + std::to_string(channels) + " is not in 1..4");
  }
  const size_t bytes = size_t(width) * size_t(height) * size_t(channels) * bytes_per_channel(type);
  if (bytes > (size_t(1) << 31)) {
    throw Error("image of " + std::to_string(width) + "x" + std::to_string(height) + " is too large");
  }
  Image img;
  img.width = width;
  img.height = height;
  img.channels = channels;
  img.type = type;
  img.color_space = color_space;
  img.data.assign(bytes, 0);
  return img;
}

float srgb_to_linear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

}  // namespace texforge
