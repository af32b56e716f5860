// Image files: OpenCV imgcodecs for PNG (8/16-bit), JPEG, BMP, TIFF and OpenEXR; a small reader and
// writer of our own for TGA, which OpenCV 4.6 does not handle.
//
// OpenCV works in BGR(A) order; texforge images are RGB(A), so every decode and encode swaps.
// 8- and 16-bit images are tagged sRGB, float images (EXR, float TIFF) linear.
// JPEG and BMP hold no alpha (it is dropped on encode); grey+alpha is written as RGBA.
//
// OpenEXR: OpenCV 4.6 disables its EXR codec unless the configuration parameter
// OPENCV_IO_ENABLE_OPENEXR is true. It is read from the environment once, on the first EXR use
// (a function-local static in grfmt_exr.cpp), so setting the variable before any imgcodecs call
// in this process is enough; enable_openexr() does that on every entry point (once).
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/image_header.hpp"
#include "io/io.hpp"

namespace texforge::io {
namespace {

void enable_openexr() {
  static const bool once = [] {
    ::setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    return true;
  }();
  (void)once;
}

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

// ---------------------------------------------------------------------------------------------
// TGA (Truevision): types 2/3 (uncompressed true-colour / grey) and 10/11 (RLE), 8-bit grey,
// 24-bit BGR and 32-bit BGRA pixels, bottom-left (default) or top-left origin.

Image decode_tga(const std::vector<uint8_t>& b, const std::string& name) {
  if (b.size() < 18) throw Error(name, "cannot decode image: TGA header truncated (" + std::to_string(b.size()) + " bytes)");
  const int id_length = b[0], cmap_type = b[1], type = b[2];
  const int cmap_length = b[5] | b[6] << 8, cmap_bits = b[7];
  const int width = b[12] | b[13] << 8, height = b[14] | b[15] << 8, depth = b[16], desc = b[17];
  if (type == 1 || type == 9) throw Error(name, "colour-mapped TGA is not supported");
  if (type != 2 && type != 3 && type != 10 && type != 11) throw Error(name, "cannot decode image: TGA image type " + std::to_string(type) + " is not supported");
  const bool grey = type == 3 || type == 11, rle = type >= 10;
  if ((grey && depth != 8) || (!grey && depth != 24 && depth != 32)) {
    throw Error(name, "TGA pixel depth " + std::to_string(depth) + " is not supported (8-bit grey, 24 or 32-bit colour)");
  }
  if (width == 0 || height == 0) throw Error(name, "cannot decode image: TGA size " + std::to_string(width) + "x" + std::to_string(height));
  const size_t bpp = size_t(depth / 8);
  size_t at = 18 + size_t(id_length) + (cmap_type == 1 ? size_t(cmap_length) * size_t((cmap_bits + 7) / 8) : 0);
  if (at > b.size()) throw Error(name, "cannot decode image: TGA truncated before the pixels");

  const size_t pixels = size_t(width) * size_t(height);
  std::vector<uint8_t> raw(pixels * bpp);
  if (!rle) {
    if (b.size() - at < raw.size()) throw Error(name, "cannot decode image: TGA pixel data truncated");
    std::memcpy(raw.data(), b.data() + at, raw.size());
  } else {
    size_t done = 0;
    while (done < pixels) {
      if (at >= b.size()) throw Error(name, "cannot decode image: TGA RLE data truncated");
      const uint8_t head = b[at++];
      const size_t n = std::min(size_t(head & 0x7f) + 1, pixels - done);  // runs may not overflow the image
      if (head & 0x80) {
        if (b.size() - at < bpp) throw Error(name, "cannot decode image: TGA RLE data truncated");
        for (size_t i = 0; i < n; ++i) std::memcpy(&raw[(done + i) * bpp], &b[at], bpp);
        at += bpp;
      } else {
        if (b.size() - at < n * bpp) throw Error(name, "cannot decode image: TGA RLE data truncated");
        std::memcpy(&raw[done * bpp], &b[at], n * bpp);
        at += n * bpp;
      }
      done += n;
    }
  }

  Image img = make_image(width, height, int(bpp), PixelType::u8, ColorSpace::srgb);
  const bool top = desc & 0x20, right_to_left = desc & 0x10;
  for (int y = 0; y < height; ++y) {
    const uint8_t* src = &raw[size_t(top ? y : height - 1 - y) * size_t(width) * bpp];
    uint8_t* dst = img.row<uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      const uint8_t* p = src + size_t(right_to_left ? width - 1 - x : x) * bpp;
      uint8_t* q = dst + size_t(x) * bpp;
      if (bpp == 1) {
        q[0] = p[0];
      } else {
        q[0] = p[2]; q[1] = p[1]; q[2] = p[0];
        if (bpp == 4) q[3] = p[3];
      }
    }
  }
  return img;
}

std::vector<uint8_t> encode_tga(const Image& img) {
  if (img.type != PixelType::u8) throw Error(std::string("TGA cannot store ") + type_name(img.type) + " images");
  if (img.width > 65535 || img.height > 65535) throw Error("TGA cannot store images over 65535 pixels wide or high");
  const int out_ch = img.channels == 1 ? 1 : (img.channels == 3 ? 3 : 4);  // grey+alpha -> BGRA
  std::vector<uint8_t> out(18, 0);
  out[2] = out_ch == 1 ? 3 : 2;
  out[12] = uint8_t(img.width); out[13] = uint8_t(img.width >> 8);
  out[14] = uint8_t(img.height); out[15] = uint8_t(img.height >> 8);
  out[16] = uint8_t(out_ch * 8);
  out[17] = uint8_t(0x20 | (out_ch == 4 ? 8 : 0));  // top-left origin, alpha bits
  out.reserve(18 + size_t(img.width) * size_t(img.height) * size_t(out_ch));
  for (int y = 0; y < img.height; ++y) {
    const uint8_t* p = img.row<uint8_t>(y);
    for (int x = 0; x < img.width; ++x, p += img.channels) {
      switch (img.channels) {
        case 1: out.push_back(p[0]); break;
        case 2: out.insert(out.end(), {p[0], p[0], p[0], p[1]}); break;
        case 3: out.insert(out.end(), {p[2], p[1], p[0]}); break;
        default: out.insert(out.end(), {p[2], p[1], p[0], p[3]}); break;
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// OpenCV

Image from_mat(const cv::Mat& decoded, const std::string& name) {
  cv::Mat m = decoded;
  PixelType type;
  switch (m.depth()) {
    case CV_8U: type = PixelType::u8; break;
    case CV_16U: type = PixelType::u16; break;
    case CV_32F: type = PixelType::f32; break;
    case CV_16F: case CV_64F: case CV_32S:
      m.convertTo(m, CV_MAKETYPE(CV_32F, m.channels()));
      type = PixelType::f32;
      break;
    default: throw Error(name, "unsupported pixel format (OpenCV depth " + std::to_string(m.depth()) + ")");
  }
  const int ch = m.channels();
  if (ch == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  else if (ch == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2RGBA);
  else if (ch != 1 && ch != 2) throw Error(name, "unsupported channel count " + std::to_string(ch));
  Image img = make_image(m.cols, m.rows, ch, type, type == PixelType::f32 ? ColorSpace::linear : ColorSpace::srgb);
  for (int y = 0; y < m.rows; ++y) std::memcpy(img.row<uint8_t>(y), m.ptr(y), img.row_bytes());
  return img;
}

cv::Mat to_mat(const Image& img, bool keep_alpha) {
  const int depth = img.type == PixelType::u8 ? CV_8U : (img.type == PixelType::u16 ? CV_16U : CV_32F);
  // The Image owns its pixels; the header only views them (const_cast: cvtColor writes a new Mat).
  cv::Mat view(img.height, img.width, CV_MAKETYPE(depth, img.channels), const_cast<uint8_t*>(img.data.data()), img.row_bytes());
  cv::Mat out;
  switch (img.channels) {
    case 1: out = view; break;
    case 2: {  // grey + alpha: OpenCV's writers take 1, 3 or 4 channels
      std::vector<cv::Mat> planes;
      cv::split(view, planes);
      if (keep_alpha) {
        cv::Mat bgra[] = {planes[0], planes[0], planes[0], planes[1]};
        cv::merge(bgra, 4, out);
      } else {
        out = planes[0];
      }
      break;
    }
    case 3: cv::cvtColor(view, out, cv::COLOR_RGB2BGR); break;
    default: cv::cvtColor(view, out, keep_alpha ? cv::COLOR_RGBA2BGRA : cv::COLOR_RGBA2BGR); break;
  }
  return out;
}

}  // namespace

namespace {

// The PNG without its iCCP chunks, or empty when it has none. libpng prints warnings about
// many real-world ICC profiles straight to stderr ("iCCP: known incorrect sRGB profile"), which
// would break the CLI's one-line diagnostics; texforge tags 8/16-bit images sRGB regardless.
std::vector<uint8_t> without_icc_profile(const std::vector<uint8_t>& png) {
  std::vector<uint8_t> out;
  size_t i = 8;
  while (i + 12 <= png.size()) {
    const size_t len = size_t(png[i]) << 24 | size_t(png[i + 1]) << 16 | size_t(png[i + 2]) << 8 | png[i + 3];
    if (len > png.size() - i - 12) break;  // damaged: leave it to the decoder to report
    if (std::memcmp(png.data() + i + 4, "iCCP", 4) == 0) {
      if (out.empty()) out.assign(png.begin(), png.begin() + long(i));
    } else if (!out.empty()) {
      out.insert(out.end(), png.begin() + long(i), png.begin() + long(i + 12 + len));
    }
    i += 12 + len;
  }
  if (!out.empty()) out.insert(out.end(), png.begin() + long(i), png.end());
  return out;
}

}  // namespace

Image decode_image(const std::vector<uint8_t>& bytes, const std::string& name) {
  enable_openexr();
  if (bytes.empty()) throw Error(name, "cannot decode image: empty file");
  if (normalize_extension(extension_of(name)) == "tga") return decode_tga(bytes, name);
  // libpng prints to stderr when a PNG is cut short; catch that common case first so a CLI error
  // stays one line.
  static const uint8_t png_magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), png_magic, 8) == 0 &&
      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()).rfind("IEND") == std::string_view::npos) {
    throw Error(name, "cannot decode image: truncated PNG");
  }
  // A JPEG cut short decodes "successfully" in libjpeg (grey fill, a warning on stderr): require
  // the end-of-image marker after the last start-of-scan (entropy-coded data stuffs every 0xFF,
  // so neither marker occurs inside a scan; an EXIF thumbnail's EOI comes before the main scan).
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) {
    const std::string_view v(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const size_t sos = v.rfind("\xFF\xDA");
    if (sos == std::string_view::npos || v.find("\xFF\xD9", sos) == std::string_view::npos)
      throw Error(name, "cannot decode image: truncated JPEG (no end-of-image marker after the last scan)");
  }
  // Only the formats texforge supports reach OpenCV, and only with a size their bytes can hold.
  const detail::ImageHeader header = detail::read_image_header(bytes, name);
  if (header.container == detail::ImageContainer::unknown) {
    throw Error(name, "cannot decode image: not a PNG, JPEG, BMP, TIFF, EXR or TGA file");
  }
  detail::check_image_budget(header, bytes.size(), name);
  const std::vector<uint8_t> stripped = header.container == detail::ImageContainer::png ? without_icc_profile(bytes) : std::vector<uint8_t>();
  const std::vector<uint8_t>& data = stripped.empty() ? bytes : stripped;
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, int(std::min<size_t>(data.size(), INT32_MAX)), CV_8U, const_cast<uint8_t*>(data.data())), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(name, "cannot decode image");
  }
  if (m.empty()) throw Error(name, "cannot decode image");
  return from_mat(m, name);
}

Image read_image(const std::string& path) {
  const std::vector<char> bytes = read_file(path);
  return decode_image(std::vector<uint8_t>(bytes.begin(), bytes.end()), path);
}

std::vector<uint8_t> encode_image(const Image& img, const std::string& extension) {
  enable_openexr();
  const std::string ext = normalize_extension(extension);
  if (img.empty() || img.channels < 1 || img.channels > 4 ||
      img.data.size() != img.row_bytes() * size_t(img.height)) {
    throw Error("cannot encode an empty or inconsistent image");
  }
  if (ext == "tga") return encode_tga(img);
  std::vector<int> params;
  bool alpha = true;
  auto need = [&](bool ok, const char* what) {
    if (!ok) throw Error(std::string(what) + " cannot store " + type_name(img.type) + " images");
  };
  if (ext == "png") {
    need(img.type != PixelType::f32, "PNG");
    params = {cv::IMWRITE_PNG_COMPRESSION, 6};
  } else if (ext == "jpg") {
    need(img.type == PixelType::u8, "JPEG");
    params = {cv::IMWRITE_JPEG_QUALITY, 95};
    alpha = false;  // JPEG has no alpha channel
  } else if (ext == "bmp") {
    need(img.type == PixelType::u8, "BMP");
    alpha = false;  // OpenCV's BMP reader returns 3 channels: store what comes back
  } else if (ext == "tiff") {
    // OpenCV's default for float TIFF is SGILOG (lossy LogLuv): ask for lossless LZW instead.
    if (img.type == PixelType::f32) params = {cv::IMWRITE_TIFF_COMPRESSION, 5};
  } else if (ext == "exr") {
    need(img.type == PixelType::f32, "OpenEXR");
    params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};
  } else {
    throw Error(ext.empty() ? std::string("image file name has no extension") : "unsupported image extension ." + ext);
  }
  std::vector<uint8_t> out;
  try {
    if (!cv::imencode("." + ext, to_mat(img, alpha), out, params)) throw Error("cannot encode image as ." + ext);
  } catch (const cv::Exception& e) {
    throw Error("cannot encode image as ." + ext + ": " + e.err);
  }
  return out;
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

}  // namespace texforge::io
