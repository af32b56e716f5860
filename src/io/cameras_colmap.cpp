// COLMAP text model (https://colmap.github.io/format.html):
//   cameras.txt  CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]
//   images.txt   IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then one line of POINTS2D[] as
//                (X, Y, POINT3D_ID) triples, which may be empty
// '#' lines are comments. The image line is the next non-blank, non-comment line; the points line
// is the line right after it whatever it holds (COLMAP's reader does the same), so an empty
// points line is never mistaken for a missing one. A points line that is not triples means the
// file is out of step (a missing points line puts the next image line there) and is an error.
#include <cmath>
#include <filesystem>
#include <map>
#include <ostream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/camera_formats.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
namespace {

bool content_line(LineCursor& cur, std::string_view& line) {
  while (cur.next(line)) {
    std::string_view s = line;
    skip_space(s);
    if (!s.empty() && s[0] != '#') return true;
  }
  return false;
}

struct Model {
  const char* name;
  int params;
};
constexpr Model kModels[] = {{"SIMPLE_PINHOLE", 3}, {"PINHOLE", 4}, {"SIMPLE_RADIAL", 4},
                             {"RADIAL", 5},         {"OPENCV", 8},  {"FULL_OPENCV", 12}};

}  // namespace

CameraSet parse_colmap(std::string_view cameras_txt, const std::string& cameras_name, std::string_view images_txt,
                       const std::string& images_name, const ImageLookup& lookup) {
  std::map<uint64_t, Camera> cameras;
  {
    LineCursor cur(cameras_txt);
    std::string_view line;
    auto fail = [&](const std::string& what) { return Error::at_line(cameras_name, cur.line_number(), what); };
    while (content_line(cur, line)) {
      std::string_view s = line;
      uint64_t id = 0;
      int64_t w = 0, h = 0;
      if (!take_number(s, id)) throw fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
      const std::string_view model = take_token(s);
      if (!take_number(s, w) || !take_number(s, h)) throw fail("expected WIDTH HEIGHT after the model");
      if (w <= 0 || h <= 0 || w > (1 << 20) || h > (1 << 20))
        throw fail("bad image size " + std::to_string(w) + "x" + std::to_string(h));
      const Model* m = nullptr;
      for (const auto& k : kModels)
        if (model == k.name) m = &k;
      if (!m) throw fail("camera model '" + printable(model) + "' is not supported (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV)");
      double p[12];
      int n = 0;
      while (n < 12 && take_number(s, p[n])) ++n;
      if (n != m->params || !at_end(s))
        throw fail(std::string(m->name) + " takes " + std::to_string(m->params) + " parameters");
      for (int i = 0; i < n; ++i)
        if (!std::isfinite(p[i])) throw fail("non-finite camera parameter");
      Camera c;
      c.width = int(w), c.height = int(h);
      const std::string_view mn = m->name;
      if (mn == "SIMPLE_PINHOLE" || mn == "SIMPLE_RADIAL" || mn == "RADIAL") {
        c.fx = c.fy = p[0], c.cx = p[1], c.cy = p[2];
        if (n >= 4) c.k1 = p[3];
        if (n >= 5) c.k2 = p[4];
      } else {
        c.fx = p[0], c.fy = p[1], c.cx = p[2], c.cy = p[3];
        if (n >= 8) c.k1 = p[4], c.k2 = p[5], c.p1 = p[6], c.p2 = p[7];
        if (n == 12) {
          c.k3 = p[8];
          if (p[9] != 0 || p[10] != 0 || p[11] != 0)
            throw fail("FULL_OPENCV with rational terms k4 k5 k6 is not supported (texforge models k1 k2 p1 p2 k3)");
        }
      }
      if (!cameras.emplace(id, c).second) throw fail("duplicate CAMERA_ID " + std::to_string(id));
    }
  }

  CameraSet set;
  std::map<uint64_t, bool> image_ids;
  LineCursor cur(images_txt);
  std::string_view line;
  auto fail = [&](const std::string& what) { return Error::at_line(images_name, cur.line_number(), what); };
  while (content_line(cur, line)) {
    const uint64_t at = cur.line_number();
    std::string_view s = line;
    uint64_t id = 0, camera_id = 0;
    double q[4], t[3];
    bool ok = take_number(s, id);
    for (int i = 0; ok && i < 4; ++i) ok = take_number(s, q[i]);
    for (int i = 0; ok && i < 3; ++i) ok = take_number(s, t[i]);
    ok = ok && take_number(s, camera_id);
    skip_space(s);
    while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
    if (!ok || s.empty()) throw fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    const std::string name(s);
    if (!image_ids.emplace(id, true).second) throw fail("duplicate IMAGE_ID " + std::to_string(id));
    const auto cam = cameras.find(camera_id);
    if (cam == cameras.end()) throw fail("CAMERA_ID " + std::to_string(camera_id) + " is not in " + cameras_name);
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!std::isfinite(norm) || !(norm > 1e-12)) throw fail("quaternion is zero or not finite");
    for (double v : t)
      if (!std::isfinite(v)) throw fail("translation is not finite");

    // The points line: the very next line, possibly empty; absent only at the end of the file.
    std::string_view points;
    if (cur.next(points)) {
      size_t tokens = 0;
      for (std::string_view p = points; !take_token(p).empty();) ++tokens;
      if (tokens % 3 != 0)
        throw fail("POINTS2D line has " + std::to_string(tokens) + " values, not (X, Y, POINT3D_ID) triples (is the points line of the image on line " + std::to_string(at) + " missing?)");
    }

    CameraView v;
    v.name = name;
    v.camera = cam->second;
    v.camera.R = rotation_from_quaternion(q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm);
    v.camera.t = {t[0], t[1], t[2]};
    if (const std::string p = camera_problem(v.camera); !p.empty()) throw Error::at_line(images_name, at, p);
    const ImageInfo img = lookup(name, images_name, at);
    if (!img.path.empty() && (img.width != v.camera.width || img.height != v.camera.height)) {
      throw Error::at_line(images_name, at, "image '" + name + "' is " + std::to_string(img.width) + "x" +
                                                std::to_string(img.height) + " but camera " + std::to_string(camera_id) +
                                                " is " + std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
    }
    v.image_path = img.path;
    set.views.push_back(std::move(v));
  }
  return set;
}

void write_colmap(const CameraSet& set, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::string base = (std::filesystem::path(dir) / "").string();
  auto f = format_double;
  write_file_atomic(base + "cameras.txt", [&](std::ostream& o) {
    o << "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      << "# Number of cameras: " << set.views.size() << "\n";
    for (size_t i = 0; i < set.views.size(); ++i) {
      const Camera& c = set.views[i].camera;
      o << i + 1;
      if (c.k1 == 0 && c.k2 == 0 && c.p1 == 0 && c.p2 == 0 && c.k3 == 0) {
        o << " PINHOLE " << c.width << ' ' << c.height << ' ' << f(c.fx) << ' ' << f(c.fy) << ' ' << f(c.cx) << ' ' << f(c.cy);
      } else {
        o << (c.k3 == 0 ? " OPENCV " : " FULL_OPENCV ") << c.width << ' ' << c.height << ' ' << f(c.fx) << ' '
          << f(c.fy) << ' ' << f(c.cx) << ' ' << f(c.cy) << ' ' << f(c.k1) << ' ' << f(c.k2) << ' ' << f(c.p1) << ' '
          << f(c.p2);
        if (c.k3 != 0) o << ' ' << f(c.k3) << " 0 0 0";
      }
      o << '\n';
    }
  });
  write_file_atomic(base + "images.txt", [&](std::ostream& o) {
    o << "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n# Number of images: " << set.views.size() << "\n";
    for (size_t i = 0; i < set.views.size(); ++i) {
      const CameraView& v = set.views[i];
      if (v.name.empty() || v.name.find('\n') != std::string::npos)
        throw Error(base + "images.txt", "image name '" + v.name + "' cannot be written");
      const auto q = quaternion_from_rotation(v.camera.R);
      o << i + 1 << ' ' << f(q[0]) << ' ' << f(q[1]) << ' ' << f(q[2]) << ' ' << f(q[3]) << ' ' << f(v.camera.t.x)
        << ' ' << f(v.camera.t.y) << ' ' << f(v.camera.t.z) << ' ' << i + 1 << ' ' << v.name << "\n\n";
    }
  });
  write_file_atomic(base + "points3D.txt", [&](std::ostream& o) { o << "# 3D point list (empty)\n"; });
}

}  // namespace texforge::io::detail
