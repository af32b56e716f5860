// Bundler v0.3 bundle file (http://www.cs.cornell.edu/~snavely/bundler/bundler-v0.3-manual.html):
//   # Bundle file v0.3
//   <num_cameras> <num_points>
//   per camera: f k1 k2 / R (3 lines) / t,  then the points (not read here)
// Projection: P = R X + t, p = -P / P.z, p' = f (1 + k1 |p|^2 + k2 |p|^4) p, pixels from the image
// centre with y up; the camera looks down -z. In OpenCV axes (y down, z forward) that is
// R' = diag(1,-1,-1) R, t' = diag(1,-1,-1) t, normalized x' = p.x, y' = -p.y, so |p| is unchanged
// and k1 k2 carry over as they are: fx = fy = f, cx = W/2, cy = H/2 (corner convention).
// The image list has one line per camera, the image path first (other fields are ignored).
#include <cmath>
#include <filesystem>
#include <ostream>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/camera_formats.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
namespace {

// Bundler's records are lines: "nc np", then per camera "f k1 k2", three rotation rows and "t",
// each exactly 3 numbers (2 for the counts). A line with too few or too many is an error there,
// never read on into the next line.
class LineNumbers {
 public:
  LineNumbers(std::string_view text, std::string name) : cur_(text), name_(std::move(name)) {}
  void next(double* out, int n, const char* what) {
    std::string_view line;
    if (!next_nonblank_line(cur_, line)) throw Error::at_line(name_, cur_.line_number(), std::string("file ends before ") + what);
    for (int k = 0; k < n; ++k) {
      if (take_number(line, out[k])) continue;
      if (!at_end(line)) throw Error::at_line(name_, cur_.line_number(), std::string("bad number in ") + what);
      throw Error::at_line(name_, cur_.line_number(), std::string(what) + " line has " + std::to_string(k) + " numbers, expected " + std::to_string(n));
    }
    if (!at_end(line)) throw Error::at_line(name_, cur_.line_number(), std::string(what) + " line has more than " + std::to_string(n) + " numbers");
  }
  LineCursor& cursor() { return cur_; }
  uint64_t line() const { return cur_.line_number(); }

 private:
  LineCursor cur_;
  std::string name_;
};

}  // namespace

CameraSet parse_bundler(std::string_view bundle, const std::string& bundle_name, std::string_view list,
                        const std::string& list_name, const ImageLookup& lookup) {
  // Image list: non-blank lines, first token each.
  std::vector<std::pair<std::string, uint64_t>> names;
  {
    LineCursor cur(list);
    std::string_view line;
    while (cur.next(line)) {
      std::string_view s = line;
      const std::string_view tok = take_token(s);
      if (!tok.empty()) names.emplace_back(std::string(tok), cur.line_number());
    }
  }
  LineNumbers in(bundle, bundle_name);
  std::string_view header;
  if (!in.cursor().next(header) || header.rfind("# Bundle file v0.3", 0) != 0)
    throw Error::at_line(bundle_name, 1, "not a Bundler v0.3 file: expected '# Bundle file v0.3'");
  double counts[2];
  in.next(counts, 2, "the camera/point count");
  const double nc = counts[0], np = counts[1];
  // A camera is 15 numbers, at least 30 bytes.
  if (!(nc >= 0) || nc != std::floor(nc) || nc > double(bundle.size() / 30 + 1) || !(np >= 0))
    throw Error::at_line(bundle_name, in.line(), "bad camera/point counts");
  const auto n = size_t(nc);
  if (names.size() != n) {
    throw Error(bundle_name, std::to_string(n) + " cameras but " + std::to_string(names.size()) + " images in " + list_name);
  }
  CameraSet set;
  for (size_t i = 0; i < n; ++i) {
    double v[15];
    static const char* parts[] = {"a camera's 'f k1 k2'", "a camera's rotation", "a camera's rotation", "a camera's rotation",
                                  "a camera's translation"};
    for (int r = 0; r < 5; ++r) in.next(v + 3 * r, 3, parts[r]);
    const uint64_t line = in.line();
    for (double x : v)
      if (!std::isfinite(x)) throw Error::at_line(bundle_name, line, "camera " + std::to_string(i) + " has a non-finite value");
    if (v[0] == 0) {
      set.warnings.push_back(bundle_name + ": camera " + std::to_string(i) + " (" + names[i].first + ") is not reconstructed (f = 0): skipped");
      continue;
    }
    CameraView view;
    view.name = names[i].first;
    Camera& c = view.camera;
    c.fx = c.fy = v[0];
    c.k1 = v[1], c.k2 = v[2];
    for (int k = 0; k < 9; ++k) c.R[size_t(k)] = (k < 3 ? 1 : -1) * v[3 + k];
    c.t = {v[12], -v[13], -v[14]};
    const ImageInfo info = lookup(view.name, list_name, names[i].second);
    c.width = info.width, c.height = info.height;
    c.cx = 0.5 * c.width, c.cy = 0.5 * c.height;
    if (const std::string p = camera_problem(c); !p.empty())
      throw Error::at_line(bundle_name, line, "camera " + std::to_string(i) + ": " + p);
    view.image_path = info.path;
    set.views.push_back(std::move(view));
  }
  return set;
}

void write_bundler(const CameraSet& set, const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  auto f = format_double;
  for (const auto& v : set.views) {
    const Camera& c = v.camera;
    // Exactly representable only: Bundler has one focal length, a centred principal point and
    // radial k1 k2. Allow the rounding of a value computed elsewhere (1e-9 relative / px).
    const bool ok = std::abs(c.fx - c.fy) <= 1e-12 * c.fx && std::abs(c.cx - 0.5 * c.width) <= 1e-9 &&
                    std::abs(c.cy - 0.5 * c.height) <= 1e-9 && c.p1 == 0 && c.p2 == 0 && c.k3 == 0;
    if (!ok)
      throw Error(path, "camera '" + v.name + "' cannot be written as Bundler (needs fx = fy, the principal point at the image centre, no p1 p2 k3)");
  }
  const std::string list = (dir / "list.txt").string();
  write_file_atomic(list, [&](std::ostream& o) {
    for (const auto& v : set.views) {
      const std::string ref = image_reference(v, dir.string());
      if (ref.empty() || ref.find_first_of(" \t\r\n") != std::string::npos)
        throw Error(list, "image name '" + ref + "' cannot be written (empty or with blanks)");
      o << ref << '\n';
    }
  });
  write_file_atomic(path, [&](std::ostream& o) {
    o << "# Bundle file v0.3\n" << set.views.size() << " 0\n";
    for (const auto& v : set.views) {
      const Camera& c = v.camera;
      o << f(c.fx) << ' ' << f(c.k1) << ' ' << f(c.k2) << '\n';
      for (int r = 0; r < 3; ++r) {
        const double s = r == 0 ? 1 : -1;
        o << f(s * c.R[size_t(3 * r)]) << ' ' << f(s * c.R[size_t(3 * r + 1)]) << ' ' << f(s * c.R[size_t(3 * r + 2)]) << '\n';
      }
      o << f(c.t.x) << ' ' << f(-c.t.y) << ' ' << f(-c.t.z) << '\n';
    }
  });
}

}  // namespace texforge::io::detail
