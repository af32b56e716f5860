// Camera files: format detection, image lookup, shared validation, dispatch to the per-format
// parsers and writers (cameras_*.cpp).
#include "io/cameras.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/camera_formats.hpp"
#include "io/image_header.hpp"
#include "io/io.hpp"

namespace fs = std::filesystem;

namespace texforge::io {
namespace detail {

std::string camera_problem(const Camera& c) {
  if (c.width <= 0 || c.height <= 0) return "image size " + std::to_string(c.width) + "x" + std::to_string(c.height);
  const double intr[] = {c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3};
  for (double v : intr)
    if (!std::isfinite(v)) return "non-finite intrinsics";
  if (!(c.fx > 0) || !(c.fy > 0)) return "focal length is not positive";
  for (double v : c.R)
    if (!std::isfinite(v)) return "non-finite rotation";
  if (!std::isfinite(c.t.x) || !std::isfinite(c.t.y) || !std::isfinite(c.t.z)) return "non-finite translation";
  // R R^T = I within what 6-digit files allow, and det R = +1 (a reflection is not a camera).
  const auto& R = c.R;
  double worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] + R[3 * i + 2] * R[3 * j + 2];
      worst = std::max(worst, std::abs(d - (i == j ? 1.0 : 0.0)));
    }
  const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (!(worst < 1e-4) || !(det > 0)) return "R is not a rotation matrix";
  return "";
}

std::string intrinsics_from_K(const double* K, double shift, Camera& c) {
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(K[i])) return "K has a non-finite value";
  if (K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1) return "K is not upper triangular with K33 = 1";
  if (std::abs(K[1]) > 1e-9 * std::abs(K[0])) return "K has skew, which texforge cameras do not model";
  c.fx = K[0];
  c.fy = K[4];
  c.cx = K[2] + shift;
  c.cy = K[5] + shift;
  return "";
}

std::array<double, 9> rotation_from_quaternion(double w, double x, double y, double z) {
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

std::array<double, 4> quaternion_from_rotation(const std::array<double, 9>& R) {
  // Shepperd: divide by the largest of 4w^2, 4x^2, 4y^2, 4z^2 so no precision is lost.
  const double tr = R[0] + R[4] + R[8];
  double w, x, y, z;
  if (tr >= R[0] && tr >= R[4] && tr >= R[8]) {
    const double s = 2 * std::sqrt(1 + tr);
    w = s / 4, x = (R[7] - R[5]) / s, y = (R[2] - R[6]) / s, z = (R[3] - R[1]) / s;
  } else if (R[0] >= R[4] && R[0] >= R[8]) {
    const double s = 2 * std::sqrt(1 + R[0] - R[4] - R[8]);
    w = (R[7] - R[5]) / s, x = s / 4, y = (R[1] + R[3]) / s, z = (R[2] + R[6]) / s;
  } else if (R[4] >= R[8]) {
    const double s = 2 * std::sqrt(1 - R[0] + R[4] - R[8]);
    w = (R[2] - R[6]) / s, x = (R[1] + R[3]) / s, y = s / 4, z = (R[5] + R[7]) / s;
  } else {
    const double s = 2 * std::sqrt(1 - R[0] - R[4] + R[8]);
    w = (R[3] - R[1]) / s, x = (R[2] + R[6]) / s, y = (R[5] + R[7]) / s, z = s / 4;
  }
  if (w < 0) w = -w, x = -x, y = -y, z = -z;  // COLMAP's habit: non-negative w
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  return {w / n, x / n, y / n, z / n};
}

std::string format_double(double v) {
  if (v == 0) return "0";  // also -0
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string image_reference(const CameraView& v, const std::string& dir) {
  if (v.image_path.empty()) return v.name;
  std::error_code ec;
  const fs::path base = fs::absolute(dir.empty() ? fs::path(".") : fs::path(dir), ec);
  const fs::path rel = fs::absolute(v.image_path, ec).lexically_relative(base);
  return rel.empty() ? v.image_path : rel.generic_string();
}

void check_writable(const CameraView& v, const std::string& file) {
  if (const std::string p = camera_problem(v.camera); !p.empty())
    throw Error(file, "cannot write camera '" + v.name + "': " + p);
}

}  // namespace detail

namespace {

using detail::ImageInfo;
using detail::ImageLookup;

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool has_image_extension(const fs::path& p) {
  static const char* exts[] = {"png", "jpg", "jpeg", "tif", "tiff", "bmp", "exr", "tga"};
  const std::string e = extension_of(p.string());
  return std::any_of(std::begin(exts), std::end(exts), [&](const char* x) { return e == x; });
}

// Width and height from the image's header: the first 256 KiB are enough for every container
// but a JPEG with huge metadata, which then gets the whole file; an unrecognised container (TGA)
// is decoded.
ImageInfo measure_image(const fs::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(name, "cannot open image");
  std::vector<uint8_t> head(256 * 1024);
  in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
  head.resize(size_t(in.gcount()));
  const bool whole = in.peek() == std::char_traits<char>::eof();
  detail::ImageHeader h;
  try {
    h = detail::read_image_header(head, name);
  } catch (const Error&) {
    if (whole) throw;
    const std::vector<char> all = read_file(name);
    h = detail::read_image_header(std::vector<uint8_t>(all.begin(), all.end()), name);
  }
  if (h.container == detail::ImageContainer::unknown) {
    const std::vector<char> all = read_file(name);
    const Image img = decode_image(std::vector<uint8_t>(all.begin(), all.end()), name);
    return {name, int(img.width), int(img.height)};
  }
  if (h.width == 0 || h.height == 0 || h.width > (1u << 20) || h.height > (1u << 20))
    throw Error(name, "image header declares size " + std::to_string(h.width) + "x" + std::to_string(h.height));
  return {name, int(h.width), int(h.height)};
}

// Candidates for `ref`: with image_dir, image_dir/ref then image_dir/<file name of ref>; without,
// each of `dirs`/ref. An absolute ref is taken as it is (or by file name in image_dir).
// With allow_missing, an image found nowhere gives {"", 0, 0} instead of an error.
ImageLookup make_lookup(std::vector<fs::path> dirs, const std::string& image_dir, bool allow_missing = false) {
  return [dirs = std::move(dirs), image_dir, allow_missing](const std::string& ref, const std::string& file, uint64_t line) {
    std::vector<fs::path> candidates;
    const fs::path r(ref);
    if (!image_dir.empty()) {
      if (!r.is_absolute()) candidates.push_back(fs::path(image_dir) / r);
      candidates.push_back(fs::path(image_dir) / r.filename());
    } else if (r.is_absolute()) {
      candidates.push_back(r);
    } else {
      for (const auto& d : dirs) candidates.push_back(d / r);
    }
    for (const auto& c : candidates)
      if (is_file(c)) return measure_image(c.lexically_normal());
    if (allow_missing) return ImageInfo{};
    const std::string where = candidates.empty() ? ref : candidates.front().lexically_normal().string();
    std::string msg = "image '" + ref + "' not found (looked for " + where;
    if (candidates.size() > 1) msg += " and " + std::to_string(candidates.size() - 1) + " more";
    msg += ")";
    throw line ? Error::at_line(file, line, msg) : Error(file, msg);
  };
}

std::string text_of(const fs::path& p) {
  const std::vector<char> b = read_file(p.string());
  return std::string(b.begin(), b.end());
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The folder holding cameras.txt + images.txt for a COLMAP path, or "".
fs::path colmap_model_dir(const fs::path& p) {
  auto model = [](const fs::path& d) { return is_file(d / "cameras.txt") && is_file(d / "images.txt"); };
  if (is_dir(p)) {
    if (model(p)) return p;
    if (model(p / "sparse" / "0")) return p / "sparse" / "0";
    if (model(p / "sparse")) return p / "sparse";
    return {};
  }
  const std::string f = p.filename().string();
  if ((f == "images.txt" || f == "cameras.txt") && model(p.parent_path())) return p.parent_path();
  return {};
}

std::vector<fs::path> cam_files(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && extension_of(e.path().string()) == "cam") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

fs::path parent_or_dot(const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); }

CameraSet read_mve(const fs::path& path, const std::string& image_dir) {
  const std::vector<fs::path> files = is_dir(path) ? cam_files(path) : std::vector<fs::path>{path};
  if (files.empty()) throw Error(path.string(), "no .cam files in this folder");
  CameraSet set;
  for (const auto& f : files) {
    const fs::path dir = image_dir.empty() ? parent_or_dot(f) : fs::path(image_dir);
    const std::string stem = f.stem().string();
    std::vector<fs::path> images;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file() && e.path().stem() == stem && has_image_extension(e.path())) images.push_back(e.path());
    if (images.empty())
      throw Error(f.string(), "image '" + stem + ".*' not found in " + dir.string() + " (png, jpg, tif, bmp, exr, tga)");
    std::sort(images.begin(), images.end());
    if (images.size() > 1)
      set.warnings.push_back(f.string() + ": several images named " + stem + ".*: using " + images[0].filename().string());
    const ImageInfo info = measure_image(images[0].lexically_normal());
    CameraView v;
    v.name = images[0].filename().string();
    v.image_path = info.path;
    v.camera = detail::parse_mve_cam(text_of(f), f.string(), info.width, info.height);
    set.views.push_back(std::move(v));
  }
  return set;
}

CameraSet read_bundler(const fs::path& path, const std::string& image_dir) {
  const fs::path dir = parent_or_dot(path);
  const fs::path candidates[] = {dir / "list.txt", dir / "image_list.txt", dir / ".." / "list.txt"};
  fs::path list;
  for (const auto& c : candidates)
    if (is_file(c)) { list = c.lexically_normal(); break; }
  if (list.empty())
    throw Error(path.string(), "Bundler image list not found (looked for list.txt, image_list.txt beside it and ../list.txt)");
  const std::string bundle = text_of(path), names = text_of(list);
  return detail::parse_bundler(bundle, path.string(), names, list.string(), make_lookup({parent_or_dot(list)}, image_dir));
}

}  // namespace

const char* camera_format_name(CameraFormat f) {
  switch (f) {
    case CameraFormat::colmap: return "colmap";
    case CameraFormat::middlebury: return "middlebury";
    case CameraFormat::bundler: return "bundler";
    case CameraFormat::mve: return "mve";
    case CameraFormat::openmvs: return "openmvs";
    case CameraFormat::json: return "json";
  }
  return "?";
}

std::optional<CameraFormat> detect_camera_format(const std::string& path_string) {
  const fs::path p(path_string);
  if (!colmap_model_dir(p).empty()) return CameraFormat::colmap;
  if (is_dir(p)) {
    if (!cam_files(p).empty()) return CameraFormat::mve;
    return std::nullopt;
  }
  const std::string ext = extension_of(path_string);
  const std::string file = p.filename().string();
  if (ext == "json") return CameraFormat::json;
  if (ext == "mvs") return CameraFormat::openmvs;
  if (ext == "out") return CameraFormat::bundler;
  if (ext == "cam") return CameraFormat::mve;
  if (ends_with(file, "par.txt")) return CameraFormat::middlebury;
  return std::nullopt;
}

CameraSet read_cameras(const std::string& path_string, const std::string& image_dir, const CameraReadOptions& options) {
  const fs::path path(path_string);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path_string, "no such file or folder");
  const auto format = detect_camera_format(path_string);
  if (!format) {
    throw Error(path_string,
                "not a camera file texforge knows (COLMAP folder or images.txt, *par.txt, *.out, .cam folder, .mvs, .json)");
  }
  CameraSet set;
  switch (*format) {
    case CameraFormat::colmap: {
      const fs::path model = colmap_model_dir(path);
      const fs::path cams = model / "cameras.txt", imgs = model / "images.txt";
      const std::vector<fs::path> dirs = {model / "images", model / ".." / "images", model / ".." / ".." / "images", model};
      set = detail::parse_colmap(text_of(cams), cams.string(), text_of(imgs), imgs.string(), make_lookup(dirs, image_dir, !options.require_images));
      break;
    }
    case CameraFormat::middlebury: {
      const double shift = options.middlebury_pixel_centers == PixelCenters::integer ? 0.5 : 0.0;
      set = detail::parse_middlebury(text_of(path), path_string, shift,
                                     make_lookup({parent_or_dot(path), parent_or_dot(path) / "images"}, image_dir));
      break;
    }
    case CameraFormat::bundler: set = read_bundler(path, image_dir); break;
    case CameraFormat::mve: set = read_mve(path, image_dir); break;
    case CameraFormat::openmvs: {
      const std::vector<char> b = read_file(path_string);
      set = detail::parse_openmvs(std::string_view(b.data(), b.size()), path_string,
                                  make_lookup({parent_or_dot(path)}, image_dir));
      break;
    }
    case CameraFormat::json:
      set = detail::parse_json(text_of(path), path_string,
                               make_lookup({parent_or_dot(path)}, image_dir, !options.require_images));
      break;
  }
  if (set.views.empty()) throw Error(path_string, "no usable cameras");
  return set;
}

void write_cameras(const CameraSet& set, const std::string& path, CameraFormat format, const CameraReadOptions& options) {
  for (const auto& v : set.views) detail::check_writable(v, path);
  switch (format) {
    case CameraFormat::colmap: detail::write_colmap(set, path); return;
    case CameraFormat::middlebury:
      detail::write_middlebury(set, path, options.middlebury_pixel_centers == PixelCenters::integer ? 0.5 : 0.0);
      return;
    case CameraFormat::bundler: detail::write_bundler(set, path); return;
    case CameraFormat::mve: detail::write_mve(set, path); return;
    case CameraFormat::json: detail::write_json(set, path); return;
    case CameraFormat::openmvs: throw Error(path, "writing OpenMVS scenes is not supported");
  }
}

}  // namespace texforge::io
