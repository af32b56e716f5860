// JPEG through libjpeg(-turbo)'s classic API. libjpeg reports errors by longjmp: each step that
// can fail runs in its own small function holding only plain pointers (the jump never skips a C++
// destructor); the decompressor is owned by a guard in the caller. Warnings are not printed.
// Grey JPEGs decode to 1 channel, YCbCr to RGB, CMYK (Adobe, inverted) to RGB.
#include <cstddef>
#include <cstdio>
// jpeglib.h needs size_t and FILE declared first.
#include <jpeglib.h>

#include <csetjmp>
#include <cstdlib>
#include <cstring>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

namespace texforge::io::detail {
namespace {

struct ErrorManager {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void on_error(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<ErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}
void on_message(j_common_ptr, int) {}

ErrorManager* install(jpeg_error_mgr* mgr) {
  auto* e = reinterpret_cast<ErrorManager*>(mgr);
  jpeg_std_error(&e->mgr);
  e->mgr.error_exit = on_error;
  e->mgr.emit_message = on_message;
  std::strcpy(e->message, "corrupt data");
  return e;
}

struct DecompressGuard {
  jpeg_decompress_struct cinfo;
  bool created = false;
  ~DecompressGuard() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

bool start(jpeg_decompress_struct* cinfo, ErrorManager* e, const uint8_t* data, size_t size, bool* created) {
  if (setjmp(e->jump)) return false;
  jpeg_create_decompress(cinfo);
  *created = true;
  jpeg_mem_src(cinfo, data, static_cast<unsigned long>(size));
  jpeg_read_header(cinfo, TRUE);
  if (cinfo->jpeg_color_space == JCS_GRAYSCALE) cinfo->out_color_space = JCS_GRAYSCALE;
  else if (cinfo->jpeg_color_space == JCS_CMYK || cinfo->jpeg_color_space == JCS_YCCK) cinfo->out_color_space = JCS_CMYK;
  else cinfo->out_color_space = JCS_RGB;
  jpeg_start_decompress(cinfo);
  return true;
}

bool read_rows(jpeg_decompress_struct* cinfo, ErrorManager* e, uint8_t* out, size_t row_bytes) {
  if (setjmp(e->jump)) return false;
  while (cinfo->output_scanline < cinfo->output_height) {
    JSAMPROW row = out + row_bytes * cinfo->output_scanline;
    jpeg_read_scanlines(cinfo, &row, 1);
  }
  jpeg_finish_decompress(cinfo);
  return true;
}

struct CompressGuard {
  jpeg_compress_struct cinfo;
  bool created = false;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  ~CompressGuard() {
    if (created) jpeg_destroy_compress(&cinfo);
    std::free(buffer);
  }
};

bool compress(CompressGuard* g, ErrorManager* e, const Image& img, int channels, int quality, uint8_t* row) {
  if (setjmp(e->jump)) return false;
  jpeg_create_compress(&g->cinfo);
  g->created = true;
  jpeg_mem_dest(&g->cinfo, &g->buffer, &g->size);
  g->cinfo.image_width = JDIMENSION(img.width);
  g->cinfo.image_height = JDIMENSION(img.height);
  g->cinfo.input_components = channels;
  g->cinfo.in_color_space = channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&g->cinfo);
  jpeg_set_quality(&g->cinfo, quality, TRUE);
  jpeg_start_compress(&g->cinfo, TRUE);
  for (int y = 0; y < img.height; ++y) {
    convert_row(img, y, channels, row);
    JSAMPROW r = row;
    jpeg_write_scanlines(&g->cinfo, &r, 1);
  }
  jpeg_finish_compress(&g->cinfo);
  return true;
}

}  // namespace

Image decode_jpeg(const std::vector<uint8_t>& bytes, const std::string& name) {
  DecompressGuard g;
  ErrorManager err;
  g.cinfo.err = &err.mgr;
  install(&err.mgr);
  if (!start(&g.cinfo, &err, bytes.data(), bytes.size(), &g.created))
    throw Error(name, std::string("cannot decode image: ") + err.message);
  const int w = int(g.cinfo.output_width), h = int(g.cinfo.output_height), comps = g.cinfo.output_components;
  if (comps != 1 && comps != 3 && comps != 4) throw Error(name, "cannot decode image: unsupported JPEG colour layout");
  Image raw = make_image(w, h, comps, PixelType::u8, ColorSpace::srgb);
  if (!read_rows(&g.cinfo, &err, raw.data.data(), raw.row_bytes()))
    throw Error(name, std::string("cannot decode image: ") + err.message);
  if (comps != 4) return raw;
  // Adobe CMYK JPEGs store inverted values: R = C' K' / 255 with C' = 255 - C stored.
  Image rgb = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0, n = size_t(w) * size_t(h); i < n; ++i) {
    const uint8_t* p = &raw.data[i * 4];
    for (int c = 0; c < 3; ++c) rgb.data[i * 3 + size_t(c)] = uint8_t((p[c] * p[3] + 127) / 255);
  }
  return rgb;
}

std::vector<uint8_t> encode_jpeg(const Image& img, int quality) {
  const int ch = img.channels <= 2 ? 1 : 3;
  CompressGuard g;
  ErrorManager err;
  g.cinfo.err = &err.mgr;
  install(&err.mgr);
  std::vector<uint8_t> row(size_t(img.width) * size_t(ch));
  if (!compress(&g, &err, img, ch, quality, row.data())) throw Error(std::string("cannot encode JPEG: ") + err.message);
  return std::vector<uint8_t>(g.buffer, g.buffer + g.size);
}

}  // namespace texforge::io::detail
