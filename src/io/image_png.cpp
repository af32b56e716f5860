// PNG reading through libpng's classic API (writing: image_png_write.cpp) (8/16-bit; palette, low-bit grey and tRNS expanded; interlace
// handled). libpng reports errors by longjmp: each step that can fail runs in its own small
// function holding only plain pointers, so the jump never skips a C++ destructor; the structs
// are owned by a guard in the caller. Warnings (iCCP profile complaints and the like) and benign
// errors are ignored, so nothing reaches stderr.
#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

namespace texforge::io::detail {
namespace {

struct Source {
  const uint8_t* data;
  size_t size, at;
  char message[160];
};

void on_error(png_structp png, png_const_charp msg) {
  if (auto* s = static_cast<Source*>(png_get_error_ptr(png))) std::snprintf(s->message, sizeof s->message, "%s", msg);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

void read_bytes(png_structp png, png_bytep out, size_t n) {
  auto* s = static_cast<Source*>(png_get_io_ptr(png));
  if (s->size - s->at < n) png_error(png, "truncated PNG");
  std::memcpy(out, s->data + s->at, n);
  s->at += n;
}

struct ReadGuard {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~ReadGuard() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

struct Layout {
  uint32_t width, height;
  int channels, bit_depth;
};

bool read_header(png_structp png, png_infop info, Layout* out) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  png_set_expand(png);  // palette -> RGB, grey < 8 bit -> 8, tRNS -> alpha
  if (png_get_bit_depth(png, info) == 16) png_set_swap(png);  // big-endian file, little-endian memory
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  *out = {png_get_image_width(png, info), png_get_image_height(png, info), png_get_channels(png, info),
          png_get_bit_depth(png, info)};
  return true;
}

bool read_pixels(png_structp png, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  return true;
}

}  // namespace

Image decode_png(const std::vector<uint8_t>& bytes, const std::string& name) {
  Source src{bytes.data(), bytes.size(), 0, "corrupt data"};
  ReadGuard g;
  g.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, on_error, on_warning);
  if (!g.png || !(g.info = png_create_info_struct(g.png))) throw Error(name, "cannot decode image: out of memory");
  png_set_read_fn(g.png, &src, read_bytes);
  png_set_benign_errors(g.png, 1);
  Layout l{};
  if (!read_header(g.png, g.info, &l)) throw Error(name, std::string("cannot decode image: ") + src.message);
  if (l.channels < 1 || l.channels > 4 || (l.bit_depth != 8 && l.bit_depth != 16))
    throw Error(name, "cannot decode image: unsupported PNG layout");
  Image img = make_image(int(l.width), int(l.height), l.channels, l.bit_depth == 16 ? PixelType::u16 : PixelType::u8, ColorSpace::srgb);
  std::vector<png_bytep> rows(l.height);
  for (uint32_t y = 0; y < l.height; ++y) rows[y] = img.row<uint8_t>(int(y));
  if (!read_pixels(g.png, rows.data())) throw Error(name, std::string("cannot decode image: ") + src.message);
  return img;
}

}  // namespace texforge::io::detail
