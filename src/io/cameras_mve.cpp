// MVE / TexRecon `.cam` (MVE CameraInfo, world-to-camera, corner pixel convention):
//   line 1: tx ty tz r00 r01 r02 r10 r11 r12 r20 r21 r22
//   line 2: f [d0 d1 [paspect [ppx ppy]]]   (defaults 0 0 1 0.5 0.5, as MVE reads them)
// MVE's focal length is relative to the larger image side in its own sense: for a "landscape"
// image ((W/H) * paspect >= 1) fx = f W, fy = fx paspect; otherwise fy = f H, fx = fy / paspect.
// ppx = cx / W, ppy = cy / H. d0 d1 are the k2/k4 radial terms MVE shares with Bundler, on
// normalized coordinates: texforge's k1 k2.
#include <cmath>
#include <filesystem>
#include <ostream>
#include <set>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/camera_formats.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
Camera parse_mve_cam(std::string_view text, const std::string& name, int width, int height) {
  LineCursor cur(text);
  std::string_view line;
  auto fail = [&](const std::string& what) { return Error::at_line(name, cur.line_number(), what); };
  if (!next_nonblank_line(cur, line)) throw Error(name, "empty .cam file");
  double e[12];
  std::string_view s = line;
  for (double& x : e)
    if (!take_number(s, x)) throw fail("expected 'tx ty tz' and the 9 rotation values on the first line");
  if (!at_end(s)) throw fail("more than 12 numbers on the first line");
  if (!next_nonblank_line(cur, line)) throw fail("missing the intrinsics line 'f d0 d1 paspect ppx ppy'");
  double in[6] = {0, 0, 0, 1, 0.5, 0.5};
  s = line;
  int n = 0;
  while (n < 6 && take_number(s, in[n])) ++n;
  if (n == 0 || n == 2 || n == 5 || !at_end(s)) throw fail("expected 'f [d0 d1 [paspect [ppx ppy]]]'");
  if (next_nonblank_line(cur, line)) throw fail("unexpected content after the intrinsics line");
  for (double x : e)
    if (!std::isfinite(x)) throw Error::at_line(name, 1, "non-finite value");
  for (double x : in)
    if (!std::isfinite(x)) throw Error::at_line(name, 2, "non-finite value");
  if (!(in[0] > 0) || !(in[3] > 0)) throw Error::at_line(name, 2, "focal length and pixel aspect must be positive");
  Camera c;
  c.width = width, c.height = height;
  c.t = {e[0], e[1], e[2]};
  for (int k = 0; k < 9; ++k) c.R[size_t(k)] = e[3 + k];
  const double f = in[0], paspect = in[3];
  if (double(width) / double(height) * paspect >= 1) {
    c.fx = f * width;
    c.fy = c.fx * paspect;
  } else {
    c.fy = f * height;
    c.fx = c.fy / paspect;
  }
  c.k1 = in[1], c.k2 = in[2];
  c.cx = in[4] * width, c.cy = in[5] * height;
  if (const std::string p = camera_problem(c); !p.empty()) throw Error(name, p);
  return c;
}

void write_mve(const CameraSet& set, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  auto f = format_double;
  std::set<std::string> stems;
  for (const auto& v : set.views) {
    const Camera& c = v.camera;
    if (!stems.insert(std::filesystem::path(v.name).stem().string()).second)
      throw Error(dir, "two images named " + std::filesystem::path(v.name).stem().string() + ".*: their .cam files would collide");
    const std::string stem = std::filesystem::path(v.name).stem().string();
    const std::string path = (std::filesystem::path(dir) / (stem + ".cam")).string();
    if (stem.empty()) throw Error(path, "camera without an image name");
    if (c.p1 != 0 || c.p2 != 0 || c.k3 != 0)
      throw Error(path, "camera '" + v.name + "' has p1 p2 k3 distortion, which .cam files cannot hold");
    const double paspect = c.fy / c.fx;
    const double flen = double(c.width) / double(c.height) * paspect >= 1 ? c.fx / c.width : c.fy / c.height;
    write_file_atomic(path, [&](std::ostream& o) {
      o << f(c.t.x) << ' ' << f(c.t.y) << ' ' << f(c.t.z);
      for (double r : c.R) o << ' ' << f(r);
      o << '\n' << f(flen) << ' ' << f(c.k1) << ' ' << f(c.k2) << ' ' << f(paspect) << ' ' << f(c.cx / c.width) << ' '
        << f(c.cy / c.height) << '\n';
    });
  }
}

}  // namespace texforge::io::detail
