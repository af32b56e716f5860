// TIFF through libtiff, from and to memory (TIFFClientOpen). Read: 8/16-bit unsigned and 32-bit
// float samples, 1-4 samples per pixel (grey, grey+alpha, RGB, RGBA), contiguous or separate
// planes, strips or tiles, any compression libtiff decodes; other layouts (palette, 1-bit, YCbCr
// JPEG, ...) through TIFFReadRGBAImage as 8-bit RGBA. Write: contiguous scanlines, LZW (lossless
// for float too). libtiff's message handlers are silenced; failures are reported by return codes.
#include <tiffio.h>

#include <algorithm>
#include <cstring>
#include <mutex>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

namespace texforge::io::detail {
namespace {

struct Memory {
  std::vector<uint8_t>* out = nullptr;  // writing
  const uint8_t* data = nullptr;        // reading
  size_t size = 0, at = 0;
};

tsize_t read_fn(thandle_t h, tdata_t buf, tsize_t n) {
  auto* m = static_cast<Memory*>(h);
  const size_t k = std::min(size_t(n), m->size - std::min(m->at, m->size));
  if (k) std::memcpy(buf, m->data + m->at, k);
  m->at += k;
  return tsize_t(k);
}
tsize_t write_fn(thandle_t h, tdata_t buf, tsize_t n) {
  auto* m = static_cast<Memory*>(h);
  if (!m->out) return 0;
  if (m->at + size_t(n) > m->out->size()) m->out->resize(m->at + size_t(n));
  std::memcpy(m->out->data() + m->at, buf, size_t(n));
  m->at += size_t(n);
  m->size = m->out->size();
  return n;
}
toff_t seek_fn(thandle_t h, toff_t off, int whence) {
  auto* m = static_cast<Memory*>(h);
  const int64_t base = whence == SEEK_SET ? 0 : (whence == SEEK_CUR ? int64_t(m->at) : int64_t(m->size));
  const int64_t to = base + int64_t(off);
  if (to < 0) return toff_t(-1);
  m->at = size_t(to);
  return toff_t(to);
}
int close_fn(thandle_t) { return 0; }
toff_t size_fn(thandle_t h) { return toff_t(static_cast<Memory*>(h)->size); }
int map_fn(thandle_t, tdata_t*, toff_t*) { return 0; }
void unmap_fn(thandle_t, tdata_t, toff_t) {}

void silence() {
  static std::once_flag once;
  std::call_once(once, [] {
    TIFFSetErrorHandler(nullptr);
    TIFFSetWarningHandler(nullptr);
  });
}

struct Handle {
  TIFF* tif = nullptr;
  ~Handle() {
    if (tif) TIFFClose(tif);
  }
};

Image read_rgba(TIFF* tif, uint32_t w, uint32_t h, const std::string& name) {
  std::vector<uint32_t> px(size_t(w) * size_t(h));
  if (!TIFFReadRGBAImageOriented(tif, w, h, px.data(), ORIENTATION_TOPLEFT, 0))
    throw Error(name, "cannot decode image: unsupported or corrupt TIFF");
  Image img = make_image(int(w), int(h), 4, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < px.size(); ++i) {
    const uint32_t p = px[i];
    uint8_t* q = &img.data[i * 4];
    q[0] = uint8_t(TIFFGetR(p)); q[1] = uint8_t(TIFFGetG(p)); q[2] = uint8_t(TIFFGetB(p)); q[3] = uint8_t(TIFFGetA(p));
  }
  return img;
}

}  // namespace

Image decode_tiff(const std::vector<uint8_t>& bytes, const std::string& name) {
  silence();
  Memory m;
  m.data = bytes.data();
  m.size = bytes.size();
  Handle h;
  h.tif = TIFFClientOpen(name.c_str(), "rm", &m, read_fn, write_fn, seek_fn, close_fn, size_fn, map_fn, unmap_fn);
  if (!h.tif) throw Error(name, "cannot decode image: corrupt TIFF header");
  uint32_t w = 0, ht = 0;
  uint16_t bits = 0, spp = 1, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG, photometric = 0;
  TIFFGetField(h.tif, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(h.tif, TIFFTAG_IMAGELENGTH, &ht);
  TIFFGetFieldDefaulted(h.tif, TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(h.tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(h.tif, TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(h.tif, TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(h.tif, TIFFTAG_PHOTOMETRIC, &photometric);
  if (w == 0 || ht == 0) throw Error(name, "cannot decode image: TIFF has no size");
  const bool direct = spp >= 1 && spp <= 4 && !(photometric == PHOTOMETRIC_PALETTE || photometric == PHOTOMETRIC_YCBCR) &&
                      (((bits == 8 || bits == 16) && format == SAMPLEFORMAT_UINT) || (bits == 32 && format == SAMPLEFORMAT_IEEEFP));
  if (!direct) return read_rgba(h.tif, w, ht, name);

  const PixelType type = bits == 8 ? PixelType::u8 : (bits == 16 ? PixelType::u16 : PixelType::f32);
  Image img = make_image(int(w), int(ht), spp, type, type == PixelType::f32 ? ColorSpace::linear : ColorSpace::srgb);
  const size_t bps = bits / 8, row_bytes = img.row_bytes();
  const bool separate = planar == PLANARCONFIG_SEPARATE && spp > 1;
  const int planes = separate ? spp : 1;
  const size_t pixel = separate ? bps : bps * spp;  // bytes per pixel inside one plane
  auto scatter = [&](const uint8_t* src, int plane, uint32_t x0, uint32_t y0, uint32_t cw, uint32_t rows, size_t src_row) {
    for (uint32_t r = 0; r < rows && y0 + r < ht; ++r) {
      uint8_t* dst = img.row<uint8_t>(int(y0 + r));
      const uint8_t* s = src + src_row * r;
      const uint32_t n = std::min(cw, w - x0);
      if (!separate) {
        std::memcpy(dst + size_t(x0) * pixel, s, size_t(n) * pixel);
      } else {
        for (uint32_t x = 0; x < n; ++x) std::memcpy(dst + (size_t(x0 + x) * spp + size_t(plane)) * bps, s + size_t(x) * bps, bps);
      }
    }
  };
  if (TIFFIsTiled(h.tif)) {
    uint32_t tw = 0, th = 0;
    TIFFGetField(h.tif, TIFFTAG_TILEWIDTH, &tw);
    TIFFGetField(h.tif, TIFFTAG_TILELENGTH, &th);
    if (tw == 0 || th == 0 || size_t(TIFFTileSize(h.tif)) < size_t(tw) * th * pixel)
      throw Error(name, "cannot decode image: corrupt TIFF tile layout");
    std::vector<uint8_t> tile(size_t(TIFFTileSize(h.tif)));
    for (int p = 0; p < planes; ++p)
      for (uint32_t y = 0; y < ht; y += th)
        for (uint32_t x = 0; x < w; x += tw) {
          if (TIFFReadTile(h.tif, tile.data(), x, y, 0, uint16_t(p)) < 0) throw Error(name, "cannot decode image: corrupt TIFF tile");
          scatter(tile.data(), p, x, y, tw, th, size_t(tw) * pixel);
        }
  } else {
    if (size_t(TIFFScanlineSize(h.tif)) < size_t(w) * pixel) throw Error(name, "cannot decode image: corrupt TIFF strip layout");
    std::vector<uint8_t> line(size_t(TIFFScanlineSize(h.tif)));
    for (int p = 0; p < planes; ++p)
      for (uint32_t y = 0; y < ht; ++y) {
        if (TIFFReadScanline(h.tif, line.data(), y, uint16_t(p)) < 0) throw Error(name, "cannot decode image: corrupt TIFF data at row " + std::to_string(y));
        scatter(line.data(), p, 0, y, w, 1, 0);
      }
  }
  (void)row_bytes;
  return img;
}

std::vector<uint8_t> encode_tiff(const Image& img) {
  silence();
  const int ch = stored_channels(img.channels, true);
  std::vector<uint8_t> out;
  Memory m;
  m.out = &out;
  Handle h;
  h.tif = TIFFClientOpen("memory", "w", &m, read_fn, write_fn, seek_fn, close_fn, size_fn, map_fn, unmap_fn);
  if (!h.tif) throw Error("cannot encode TIFF");
  const uint16_t bits = uint16_t(bytes_per_channel(img.type) * 8);
  TIFFSetField(h.tif, TIFFTAG_IMAGEWIDTH, uint32_t(img.width));
  TIFFSetField(h.tif, TIFFTAG_IMAGELENGTH, uint32_t(img.height));
  TIFFSetField(h.tif, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(h.tif, TIFFTAG_SAMPLESPERPIXEL, uint16_t(ch));
  TIFFSetField(h.tif, TIFFTAG_SAMPLEFORMAT, uint16_t(img.type == PixelType::f32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT));
  TIFFSetField(h.tif, TIFFTAG_PHOTOMETRIC, uint16_t(ch >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK));
  TIFFSetField(h.tif, TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG));
  TIFFSetField(h.tif, TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_LZW));
  TIFFSetField(h.tif, TIFFTAG_ORIENTATION, uint16_t(ORIENTATION_TOPLEFT));
  if (ch == 4) {
    const uint16_t extra = EXTRASAMPLE_UNASSALPHA;
    TIFFSetField(h.tif, TIFFTAG_EXTRASAMPLES, uint16_t(1), &extra);
  }
  TIFFSetField(h.tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(h.tif, 0));
  std::vector<uint8_t> row(size_t(img.width) * size_t(ch) * bytes_per_channel(img.type));
  for (int y = 0; y < img.height; ++y) {
    convert_row(img, y, ch, row.data());
    if (TIFFWriteScanline(h.tif, row.data(), uint32_t(y), 0) < 0) throw Error("cannot encode TIFF");
  }
  TIFFClose(h.tif);  // flushes the directory into `out`
  h.tif = nullptr;
  return out;
}

}  // namespace texforge::io::detail
