// Internal: one parser and one writer per camera format, dispatched by cameras.cpp.
// Parsers take the bytes of the camera file(s) and an ImageLookup, so they never touch the
// filesystem themselves (the fuzz targets pass a lookup that returns a fixed size).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "io/cameras.hpp"

namespace texforge::io::detail {

struct ImageInfo {
  std::string path;  // where the image was found
  int width = 0, height = 0;
};

// The image a camera file refers to (`ref`, as the file spells it), found and measured; throws
// texforge::Error at file:line when it is missing or unreadable (or, where the reader allows
// missing images, returns {"", 0, 0}).
using ImageLookup = std::function<ImageInfo(const std::string& ref, const std::string& file, uint64_t line)>;

CameraSet parse_colmap(std::string_view cameras_txt, const std::string& cameras_name, std::string_view images_txt,
                       const std::string& images_name, const ImageLookup& lookup);
// `centre_shift` is added to k13 and k23 (0.5 for integer pixel centres).
CameraSet parse_middlebury(std::string_view text, const std::string& name, double centre_shift,
                           const ImageLookup& lookup);
CameraSet parse_bundler(std::string_view bundle, const std::string& bundle_name, std::string_view list,
                        const std::string& list_name, const ImageLookup& lookup);
// One .cam file for an image of width x height.
Camera parse_mve_cam(std::string_view text, const std::string& name, int width, int height);
CameraSet parse_openmvs(std::string_view bytes, const std::string& name, const ImageLookup& lookup);
CameraSet parse_json(std::string_view text, const std::string& name, const ImageLookup& lookup);

// Writers: `path` as write_cameras documents it.
void write_colmap(const CameraSet& set, const std::string& dir);
void write_middlebury(const CameraSet& set, const std::string& path, double centre_shift);
void write_bundler(const CameraSet& set, const std::string& path);
void write_mve(const CameraSet& set, const std::string& dir);
void write_json(const CameraSet& set, const std::string& path);

// ---- shared helpers (cameras.cpp) ----

// "" when `c` is usable (positive size and focal lengths, finite numbers, R a proper rotation),
// else what is wrong, for a message.
std::string camera_problem(const Camera& c);
// fx fy cx cy from a row-major 3x3 K (cx = K13 + shift); "" or what is wrong (skew, bottom row).
std::string intrinsics_from_K(const double* K, double shift, Camera& c);
// Unit quaternion (w, x, y, z) <-> row-major rotation, Hamilton convention as COLMAP uses.
std::array<double, 9> rotation_from_quaternion(double w, double x, double y, double z);
std::array<double, 4> quaternion_from_rotation(const std::array<double, 9>& R);
// Shortest text that reads back as the same double.
std::string format_double(double v);
// `image_path` relative to `dir` for writing into a camera file (the view's name if no path).
std::string image_reference(const CameraView& v, const std::string& dir);
// Throws when the view's camera is unusable (see camera_problem), naming `file`.
void check_writable(const CameraView& v, const std::string& file);

}  // namespace texforge::io::detail
