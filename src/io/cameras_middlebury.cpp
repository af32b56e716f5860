// Middlebury multi-view stereo `*_par.txt`:
//   N
//   imgname.png k11 k12 k13 k21 k22 k23 k31 k32 k33 r11 r12 r13 r21 r22 r23 r31 r32 r33 t1 t2 t3
// (N lines), P = K [R | t] world to pixels. Blank lines are skipped; the count must match.
#include <cmath>
#include <filesystem>
#include <ostream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/camera_formats.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
CameraSet parse_middlebury(std::string_view text, const std::string& name, double shift, const ImageLookup& lookup) {
  LineCursor cur(text);
  std::string_view line;
  auto fail = [&](const std::string& what) { return Error::at_line(name, cur.line_number(), what); };
  if (!next_nonblank_line(cur, line)) throw Error(name, "empty file: expected the number of images");
  int64_t n = 0;
  std::string_view s = line;
  if (!take_number(s, n) || !at_end(s)) throw fail("expected the number of images");
  // A camera line holds a name and 21 numbers: at least 43 bytes.
  if (n <= 0 || uint64_t(n) > text.size() / 43 + 1)
    throw fail("image count " + std::to_string(n) + " is impossible for a file of " + std::to_string(text.size()) + " bytes");
  CameraSet set;
  for (int64_t i = 0; i < n; ++i) {
    if (!next_nonblank_line(cur, line)) throw fail("file ends after " + std::to_string(i) + " of " + std::to_string(n) + " cameras");
    s = line;
    const std::string_view img = take_token(s);
    double v[21];
    for (int k = 0; k < 21; ++k)
      if (!take_number(s, v[k])) throw fail("expected 'name k11..k33 r11..r33 t1 t2 t3' (21 numbers)");
    if (!at_end(s)) throw fail("more than 21 numbers on a camera line");
    for (double x : v)
      if (!std::isfinite(x)) throw fail("non-finite number");
    CameraView view;
    view.name = std::string(img);
    Camera& c = view.camera;
    if (const std::string p = intrinsics_from_K(v, shift, c); !p.empty()) throw fail(p);
    for (int k = 0; k < 9; ++k) c.R[size_t(k)] = v[9 + k];
    c.t = {v[18], v[19], v[20]};
    const ImageInfo info = lookup(view.name, name, cur.line_number());
    c.width = info.width, c.height = info.height;
    if (const std::string p = camera_problem(c); !p.empty()) throw fail(p);
    view.image_path = info.path;
    set.views.push_back(std::move(view));
  }
  if (next_nonblank_line(cur, line)) throw fail("more camera lines than the count (" + std::to_string(n) + ") says");
  return set;
}

void write_middlebury(const CameraSet& set, const std::string& path, double shift) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  write_file_atomic(path, [&](std::ostream& o) {
    o << set.views.size() << '\n';
    for (const auto& v : set.views) {
      const Camera& c = v.camera;
      if (c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0)
        throw Error(path, "camera '" + v.name + "' has lens distortion, which Middlebury par.txt cannot hold");
      const std::string ref = image_reference(v, dir);
      if (ref.empty() || ref.find_first_of(" \t\r\n") != std::string::npos)
        throw Error(path, "image name '" + ref + "' cannot be written (empty or with blanks)");
      const double K[9] = {c.fx, 0, c.cx - shift, 0, c.fy, c.cy - shift, 0, 0, 1};
      o << ref;
      for (double k : K) o << ' ' << format_double(k);
      for (double r : c.R) o << ' ' << format_double(r);
      o << ' ' << format_double(c.t.x) << ' ' << format_double(c.t.y) << ' ' << format_double(c.t.z) << '\n';
    }
  });
}

}  // namespace texforge::io::detail
