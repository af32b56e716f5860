// Image files: PNG (8/16-bit), JPEG, BMP, TIFF (8/16-bit, float), OpenEXR (float) and TGA, each
// through its own library (image_codecs.hpp: libpng, libjpeg-turbo, stb_image for reading BMP,
// libtiff, OpenEXR) or our own code (TGA, writing BMP). This file checks what comes in (container
// sniffing, declared-size budget, truncation), dispatches, and checks what each format can store.
//
// texforge images are RGB(A) ordered; 8- and 16-bit images are tagged sRGB, float images (EXR,
// float TIFF) linear. JPEG and BMP hold no alpha (it is dropped on encode); grey+alpha is written
// as RGBA (PNG, TIFF, EXR, TGA), so every format reads back 1, 3 or 4 channels from what it wrote.
//
// (Until December 2026 this went through OpenCV's imgcodecs, which loads GDAL, GDCM, Poppler and
// ~100 other libraries into every texforge process: ~45 MB of resident memory before any work.)
#include <algorithm>
#include <cstring>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/image_codecs.hpp"
#include "io/image_header.hpp"
#include "io/io.hpp"

namespace texforge::io {

namespace detail {

namespace {
template <typename T>
void convert_pixels(const T* in, int in_ch, int width, int out_ch, T* out, T opaque) {
  for (int x = 0; x < width; ++x, in += in_ch, out += out_ch) {
    const bool grey = in_ch <= 2;
    const T r = in[0], g = grey ? in[0] : in[1], b = grey ? in[0] : in[2];
    const T a = in_ch == 2 ? in[1] : (in_ch == 4 ? in[3] : opaque);
    switch (out_ch) {
      case 1: out[0] = r; break;
      case 3: out[0] = r; out[1] = g; out[2] = b; break;
      default: out[0] = r; out[1] = g; out[2] = b; out[3] = a; break;
    }
  }
}
}  // namespace

void convert_row(const Image& img, int y, int out_channels, uint8_t* out) {
  if (out_channels == img.channels) {
    std::memcpy(out, img.row<uint8_t>(y), img.row_bytes());
    return;
  }
  switch (img.type) {
    case PixelType::u8: convert_pixels(img.row<uint8_t>(y), img.channels, img.width, out_channels, out, uint8_t(255)); break;
    case PixelType::u16:
      convert_pixels(img.row<uint16_t>(y), img.channels, img.width, out_channels, reinterpret_cast<uint16_t*>(out), uint16_t(65535));
      break;
    case PixelType::f32:
      convert_pixels(img.row<float>(y), img.channels, img.width, out_channels, reinterpret_cast<float*>(out), 1.f);
      break;
  }
}

}  // namespace detail

namespace {

std::string normalize_extension(std::string ext) {
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == "jpeg") ext = "jpg";
  if (ext == "tif") ext = "tiff";
  return ext;
}

const char* type_name(PixelType t) {
  switch (t) {
    case PixelType::u8: return "8-bit";
    case PixelType::u16: return "16-bit";
    case PixelType::f32: return "float";
  }
  return "?";
}

}  // namespace

Image decode_image(const std::vector<uint8_t>& bytes, const std::string& name) {
  if (bytes.empty()) throw Error(name, "cannot decode image: empty file");
  if (normalize_extension(extension_of(name)) == "tga") return detail::decode_tga(bytes, name);
  // A PNG cut short: say so plainly (libpng's own message would be about a missing chunk).
  static const uint8_t png_magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), png_magic, 8) == 0 &&
      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()).rfind("IEND") == std::string_view::npos) {
    throw Error(name, "cannot decode image: truncated PNG");
  }
  // A JPEG cut short decodes "successfully" in libjpeg (grey fill and a warning): require the
  // end-of-image marker after the last start-of-scan (entropy-coded data stuffs every 0xFF, so
  // neither marker occurs inside a scan; an EXIF thumbnail's EOI comes before the main scan).
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) {
    const std::string_view v(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const size_t sos = v.rfind("\xFF\xDA");
    if (sos == std::string_view::npos || v.find("\xFF\xD9", sos) == std::string_view::npos)
      throw Error(name, "cannot decode image: truncated JPEG (no end-of-image marker after the last scan)");
  }
  // Only the formats texforge supports reach a decoder, and only with a size their bytes can hold.
  const detail::ImageHeader header = detail::read_image_header(bytes, name);
  if (header.container == detail::ImageContainer::unknown) {
    throw Error(name, "cannot decode image: not a PNG, JPEG, WebP, BMP, TIFF, EXR or TGA file");
  }
  detail::check_image_budget(header, bytes.size(), name);
  switch (header.container) {
    case detail::ImageContainer::png: return detail::decode_png(bytes, name);
    case detail::ImageContainer::jpeg: return detail::decode_jpeg(bytes, name);
    case detail::ImageContainer::bmp: return detail::decode_bmp(bytes, name);
    case detail::ImageContainer::tiff: return detail::decode_tiff(bytes, name);
    case detail::ImageContainer::exr: return detail::decode_exr(bytes, name);
    case detail::ImageContainer::webp: return detail::decode_webp(bytes, name);
    case detail::ImageContainer::unknown: break;
  }
  throw Error(name, "cannot decode image: unknown container");
}

Image read_image(const std::string& path) {
  const std::vector<char> bytes = read_file(path);
  return decode_image(std::vector<uint8_t>(bytes.begin(), bytes.end()), path);
}

std::vector<uint8_t> encode_image(const Image& img, const std::string& extension) {
  const std::string ext = normalize_extension(extension);
  if (img.empty() || img.channels < 1 || img.channels > 4 ||
      img.data.size() != img.row_bytes() * size_t(img.height)) {
    throw Error("cannot encode an empty or inconsistent image");
  }
  auto need = [&](bool ok, const char* what) {
    if (!ok) throw Error(std::string(what) + " cannot store " + type_name(img.type) + " images");
  };
  if (ext == "png") {
    need(img.type != PixelType::f32, "PNG");
    return detail::encode_png(img);
  }
  if (ext == "jpg") {
    need(img.type == PixelType::u8, "JPEG");
    return detail::encode_jpeg(img, 95);
  }
  if (ext == "bmp") {
    need(img.type == PixelType::u8, "BMP");
    return detail::encode_bmp(img);
  }
  if (ext == "tga") {
    need(img.type == PixelType::u8, "TGA");
    return detail::encode_tga(img);
  }
  if (ext == "tiff") return detail::encode_tiff(img);
  if (ext == "exr") {
    need(img.type == PixelType::f32, "OpenEXR");
    return detail::encode_exr(img);
  }
  throw Error(ext.empty() ? std::string("image file name has no extension") : "unsupported image extension ." + ext);
}

void write_image(const Image& img, const std::string& path) {
  const std::string ext = extension_of(path);
  std::vector<uint8_t> bytes;
  try {
    bytes = encode_image(img, ext);
  } catch (const Error& e) {
    throw Error(path, e.message());
  }
  write_file_atomic(path, bytes.data(), bytes.size());
}

// --- JPEG at a quality (texforge optimize, issue 14) ---
std::vector<uint8_t> encode_jpeg(const Image& img, int quality) {
  if (img.empty() || img.type != PixelType::u8 || img.channels < 1 || img.channels > 4 ||
      img.data.size() != img.row_bytes() * size_t(img.height)) {
    throw Error("JPEG encoding needs a non-empty 8-bit image");
  }
  if (quality < 1 || quality > 100) throw Error("JPEG quality " + std::to_string(quality) + " is outside 1..100");
  return detail::encode_jpeg(img, quality);
}
// --- end optimize block ---

}  // namespace texforge::io
