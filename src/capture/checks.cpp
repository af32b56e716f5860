// Capture sanity checks: views, silhouettes, cameras; what the photos saw (checks.hpp).
#include "capture/checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <tbb/parallel_for.h>

namespace texforge {

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, std::abs(a) < 1e-9 ? 0.0 : a);  // no -0 or 1e-17 from rounding
  return b;
}

std::string view_name(const std::vector<std::string>& names, size_t i) {
  return i < names.size() && !names[i].empty() ? names[i] : "view " + std::to_string(i);
}

// "a, b, c" (at most 8 names, then "and N more").
std::string name_list(const std::vector<size_t>& idx, const std::vector<std::string>& names) {
  std::string s;
  for (size_t k = 0; k < idx.size() && k < 8; ++k) s += (k ? ", " : "") + view_name(names, idx[k]);
  if (idx.size() > 8) s += " and " + std::to_string(idx.size() - 8) + " more";
  return s;
}

// "a, b, c" of per-view numbers (the first 8 of idx); one number when they all print alike.
std::string number_list(const std::vector<size_t>& idx, const std::vector<double>& v, const char* f) {
  std::string s;
  bool same = true;
  for (size_t k = 0; k < idx.size() && k < 8; ++k) {
    const std::string x = fmt(f, v[idx[k]]);
    same = same && (k == 0 || x == fmt(f, v[idx[0]]));
    s += (k ? ", " : "") + x;
  }
  if (same && !idx.empty()) return fmt(f, v[idx[0]]);
  if (idx.size() > 8) s += ", ...";
  return s;
}

double det3(const double A[3][3]) {
  return A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
         A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
}

// Least-squares point nearest to the lines (o_i, d_i) with use[i]: sum (I - d d^T)(x - o) = 0.
// False when the lines are (nearly) parallel.
bool nearest_point(const std::vector<Vec3d>& o, const std::vector<Vec3d>& d, const std::vector<bool>& use, Vec3d& x) {
  double A[3][3] = {}, b[3] = {};
  size_t m = 0;
  for (size_t c = 0; c < o.size(); ++c) {
    if (!use[c]) continue;
    ++m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double a = (i == j ? 1.0 : 0.0) - d[c][i] * d[c][j];
        A[i][j] += a;
        b[i] += a * o[c][j];
      }
  }
  if (m < 2) return false;
  for (auto& row : A)
    for (double& a : row) a /= double(m);
  for (double& v : b) v /= double(m);
  const double det = det3(A);  // eigenvalues of A / m lie in [0, 1]; parallel lines make one 0
  if (!(det > 1e-8)) return false;
  for (int k = 0; k < 3; ++k) {  // Cramer's rule
    double M[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[i][j] = j == k ? b[i] : A[i][j];
    x[k] = det3(M) / det;
  }
  return std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(x.z);
}

// The ring's up axis: the cameras' mean image-up direction when they agree on one (|mean| >= 0.3;
// image rows run down, so up is -y); else (images turned by 90 degrees, say) the normal of the
// plane the camera centres lie nearest to (power iteration on trace - covariance), pointing away
// from the mean viewing direction (cameras look down at an object on a table); none when the
// centres are not near a plane or the cameras look level.
std::optional<Vec3d> ring_up(const std::vector<Camera>& cams) {
  const size_t n = cams.size();
  if (n < 3) return std::nullopt;
  Vec3d up{0, 0, 0}, mean{0, 0, 0}, look{0, 0, 0};
  for (const Camera& cam : cams) up = up - Vec3d{cam.R[3], cam.R[4], cam.R[5]};
  if (length(up) >= 0.3 * double(n)) return normalized(up);
  for (const Camera& cam : cams) mean = mean + camera_center(cam) * (1.0 / double(n)), look = look + normalized(viewing_direction(cam));
  double C[3][3] = {};
  for (const Camera& cam : cams) {
    const Vec3d d = camera_center(cam) - mean;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) C[i][j] += d[i] * d[j] / double(n);
  }
  const double tr = C[0][0] + C[1][1] + C[2][2];
  if (!(tr > 0)) return std::nullopt;
  Vec3d v{0.5773, 0.5774, 0.5775};
  for (int it = 0; it < 200; ++it) {  // largest eigenvector of tr I - C = smallest of C
    Vec3d w;
    for (int i = 0; i < 3; ++i) w[i] = tr * v[i] - (C[i][0] * v.x + C[i][1] * v.y + C[i][2] * v.z);
    if (!(length(w) > 0)) return std::nullopt;
    v = normalized(w);
  }
  const double lmin = v.x * (C[0][0] * v.x + C[0][1] * v.y + C[0][2] * v.z) + v.y * (C[1][0] * v.x + C[1][1] * v.y + C[1][2] * v.z) +
                      v.z * (C[2][0] * v.x + C[2][1] * v.y + C[2][2] * v.z);
  if (!(lmin < 0.1 * tr)) return std::nullopt;  // the centres spread in 3D: no ring
  const double s = dot(look, v) / double(n);
  if (std::abs(s) < 0.05) return std::nullopt;  // looking level: up and down look alike
  return s < 0 ? v : v * -1.0;
}

}  // namespace

CameraGeometry camera_geometry(const std::vector<Camera>& cams) {
  CameraGeometry g;
  const size_t n = cams.size();
  std::vector<Vec3d> o(n), d(n);
  for (size_t i = 0; i < n; ++i) o[i] = camera_center(cams[i]), d[i] = normalized(viewing_direction(cams[i]));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      g.axis_spread_deg = std::max(g.axis_spread_deg, std::acos(std::clamp(dot(d[i], d[j]), -1.0, 1.0)) * kDeg);
  g.axis_distance.assign(n, 0), g.off_axis_deg.assign(n, 0), g.behind.assign(n, false), g.outside.assign(n, false);
  std::vector<bool> use(n, true);
  Vec3d x;
  if (!nearest_point(o, d, use, x)) return g;
  g.converges = true;
  const auto measure = [&](const Vec3d& p) {
    for (size_t i = 0; i < n; ++i) {
      const Vec3d v = p - o[i];
      const double along = dot(v, d[i]), len = length(v);
      g.axis_distance[i] = length(v - d[i] * along);
      g.off_axis_deg[i] = len > 0 ? std::acos(std::clamp(along / len, -1.0, 1.0)) * kDeg : 0;
      g.behind[i] = !(along > 0);
      g.outside[i] = false;
      if (g.behind[i]) continue;
      const std::optional<Vec2d> px = project(cams[i], p);
      g.outside[i] = !px.has_value() || !(px->x >= 0 && px->y >= 0 && px->x < cams[i].width && px->y < cams[i].height);
    }
  };
  measure(x);
  // Cameras that do not see the point pull it off; solve again without them (the rest must still
  // be at least two cameras with a unique nearest point).
  for (int round = 0; round < 2; ++round) {
    std::vector<bool> next(n);
    size_t kept = 0;
    for (size_t i = 0; i < n; ++i) kept += next[i] = use[i] && !g.behind[i] && !g.outside[i];
    if (next == use || kept < 2) break;
    Vec3d y;
    if (!nearest_point(o, d, next, y)) break;
    use = next, x = y;
    measure(x);
  }
  g.point = x;
  return g;
}

MaskStats mask_stats(const Image& m) {
  MaskStats s;
  if (m.empty() || m.width <= 0 || m.height <= 0) return s;
  uint64_t on = 0;
  for (int y = 0; y < m.height; ++y) {
    const uint8_t* row = m.row<uint8_t>(y);
    for (int x = 0; x < m.width; ++x) on += row[x] >= 128;
    if (y == 0 || y == m.height - 1) {
      s.border_pixels += uint64_t(m.width);
      for (int x = 0; x < m.width; ++x) s.border_object += row[x] >= 128;
    } else {
      s.border_pixels += m.width > 1 ? 2 : 1;
      s.border_object += (row[0] >= 128) + (m.width > 1 && row[m.width - 1] >= 128);
    }
  }
  s.foreground = double(on) / (double(m.width) * double(m.height));
  return s;
}

std::vector<CaptureFinding> check_capture_views(const std::vector<SilhouetteView>& views, const std::vector<std::string>& names,
                                                const CaptureCheckOptions& o) {
  std::vector<CaptureFinding> out;
  const auto add = [&](FindingLevel level, const char* code, std::vector<size_t> idx, std::string message) {
    out.push_back({level, code, std::move(idx), std::move(message)});
  };
  const size_t n = views.size();
  if (n < size_t(std::max(1, o.min_views))) {
    std::vector<size_t> all(n);
    for (size_t i = 0; i < n; ++i) all[i] = i;
    add(FindingLevel::error, "few_views", all,
        std::to_string(n) + (n == 1 ? " view" : " views") + ": a visual hull needs at least " + std::to_string(std::max(1, o.min_views)) +
            " calibrated views from different directions (one or two carve a cone or a wedge, not the object); " +
            std::to_string(std::max(8, o.recommended_views)) + " or more around the object give a usable shape");
  } else if (n < size_t(o.recommended_views)) {
    add(FindingLevel::warning, "few_views", {},
        std::to_string(n) + " views: the visual hull of few views is coarse (ridges where their cones meet); " +
            std::to_string(std::max(8, o.recommended_views)) + " or more around the object give a usable shape");
  }

  // Silhouettes.
  std::vector<MaskStats> st(n);
  for (size_t i = 0; i < n; ++i) st[i] = mask_stats(views[i].mask);
  std::vector<size_t> empty, full, fills, leaves;
  std::vector<double> fg(n), border(n);
  for (size_t i = 0; i < n; ++i) {
    fg[i] = 100 * st[i].foreground;
    border[i] = st[i].border_pixels ? 100.0 * double(st[i].border_object) / double(st[i].border_pixels) : 0;
    if (st[i].foreground < o.empty_fraction) empty.push_back(i);
    else if (st[i].foreground > o.full_fraction) full.push_back(i);
    else if (border[i] > 100 * o.fill_border) fills.push_back(i);
    else if (st[i].border_object >= uint64_t(std::max(1, o.touch_border_pixels)) && border[i] >= 100 * o.touch_border)
      leaves.push_back(i);
  }
  if (!empty.empty())
    add(FindingLevel::error, "empty_silhouette", empty,
        name_list(empty, names) + ": nothing segmented as object (" + number_list(empty, fg, "%.2f") +
            "% of the image): an all-black or all-white photo, or no plain backdrop; a view that sees only background carves "
            "away everything in front of it (give masks, or leave the view out)");
  if (!full.empty())
    add(FindingLevel::error, "full_silhouette", full,
        name_list(full, names) + ": everything segmented as object (" + number_list(full, fg, "%.1f") +
            "% of the image): an all-black or all-white photo, or a backdrop the object's colour; such a view bounds nothing "
            "(give masks, or leave the view out)");
  if (!fills.empty())
    add(2 * fills.size() > n ? FindingLevel::error : FindingLevel::warning, "fills_frame", fills,
        name_list(fills, names) + ": the object fills the frame (it covers " + number_list(fills, border, "%.0f") +
            "% of the image border): the camera is too close or the backdrop was taken for object; these views bound the hull "
            "only by their frames" +
            (2 * fills.size() > n ? std::string(", and they are more than half of the " + std::to_string(n)) : std::string()));
  if (!leaves.empty())
    add(FindingLevel::warning, "leaves_frame", leaves,
        name_list(leaves, names) + ": the object leaves the frame (it touches " + number_list(leaves, border, "%.1f") +
            "% of the image border): these views do not bound it beyond their frames");

  // Cameras.
  if (n >= 2) {
    std::vector<Camera> cams(n);
    for (size_t i = 0; i < n; ++i) cams[i] = views[i].camera;
    const CameraGeometry g = camera_geometry(cams);
    if (g.axis_spread_deg < o.min_axis_spread_deg || !g.converges) {
      add(FindingLevel::error, "parallel_axes", {},
          "the cameras' optical axes are " + std::string(g.converges ? "nearly " : "") + "parallel (at most " +
              fmt("%.1f", g.axis_spread_deg) +
              " degrees apart): a visual hull needs views from around the object (their silhouettes' cones must cross)");
    } else {
      if (g.axis_spread_deg < o.low_axis_spread_deg)
        add(FindingLevel::warning, "narrow_axes", {},
            "the cameras' optical axes span only " + fmt("%.0f", g.axis_spread_deg) +
                " degrees: the hull is long and coarse along the viewing direction; views from around the object bound it");
      std::vector<size_t> behind, outside;
      for (size_t i = 0; i < n; ++i) {
        if (g.behind[i]) behind.push_back(i);
        else if (g.outside[i]) outside.push_back(i);
      }
      const std::string at = "(" + fmt("%.3g", g.point.x) + ", " + fmt("%.3g", g.point.y) + ", " + fmt("%.3g", g.point.z) + ")";
      if (!behind.empty())
        add(FindingLevel::error, "camera_behind", behind,
            (behind.size() == 1 ? "camera " + name_list(behind, names) + " looks" : "cameras " + name_list(behind, names) + " look") +
                " away from the point the other cameras look at " + at + ", which lies behind " + (behind.size() == 1 ? "it" : "them") +
                " (optical axis " + number_list(behind, g.axis_distance, "%.3g") + " from it, " +
                number_list(behind, g.off_axis_deg, "%.0f") +
                " degrees off axis); the hull keeps only points in front of every camera (check the camera file)");
      if (!outside.empty())
        add(FindingLevel::warning, "camera_off_target", outside,
            (outside.size() == 1 ? "camera " + name_list(outside, names) + " does" : "cameras " + name_list(outside, names) + " do") +
                " not see the point the other cameras look at " + at + ", which lies outside " + (outside.size() == 1 ? "its" : "their") +
                " image (optical axis " + number_list(outside, g.axis_distance, "%.3g") + " from it, " +
                number_list(outside, g.off_axis_deg, "%.0f") + " degrees off axis); they bound nothing there");
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const CaptureFinding& a, const CaptureFinding& b) { return a.level == FindingLevel::error && b.level != FindingLevel::error; });
  return out;
}

std::vector<size_t> views_leaving_frame(const std::vector<CaptureFinding>& findings) {
  std::vector<size_t> v;
  for (const CaptureFinding& f : findings)
    if (f.code == "leaves_frame" || f.code == "fills_frame") v.insert(v.end(), f.views.begin(), f.views.end());
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

Image mesh_mask(const Mesh& mesh, const Camera& cam) {
  const int W = cam.width, H = cam.height;
  Image out = make_image(std::max(0, W), std::max(0, H), 1, PixelType::u8, ColorSpace::linear);
  if (W <= 0 || H <= 0) return out;
  std::vector<Vec2d> px(mesh.positions.size());
  std::vector<uint8_t> ok(mesh.positions.size());
  for (size_t v = 0; v < px.size(); ++v) {
    const auto p = project(cam, to_double(mesh.positions[v]));
    ok[v] = p.has_value();
    if (p) px[v] = *p;
  }
  for (const Tri& t : mesh.triangles) {
    if (!ok[t[0]] || !ok[t[1]] || !ok[t[2]]) continue;
    const Vec2d a = px[t[0]], b = px[t[1]], c = px[t[2]];
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area == 0) continue;
    if (!std::isfinite(area)) continue;
    const double sg = area > 0 ? 1 : -1;
    // Pixel range, clamped in floating point first (a corner near the camera plane projects far away).
    const auto lo = [](double v, int n) { return int(std::floor(std::clamp(v - 0.5, -1.0, double(n)))); };
    const auto hi = [](double v, int n) { return int(std::ceil(std::clamp(v - 0.5, -1.0, double(n)))); };
    const int x0 = std::max(0, lo(std::min({a.x, b.x, c.x}), W)), x1 = std::min(W - 1, hi(std::max({a.x, b.x, c.x}), W));
    const int y0 = std::max(0, lo(std::min({a.y, b.y, c.y}), H)), y1 = std::min(H - 1, hi(std::max({a.y, b.y, c.y}), H));
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = out.row<uint8_t>(y);
      for (int x = x0; x <= x1; ++x) {
        const double qx = x + 0.5, qy = y + 0.5;  // pixel centre
        const double e0 = sg * ((b.x - a.x) * (qy - a.y) - (b.y - a.y) * (qx - a.x));
        const double e1 = sg * ((c.x - b.x) * (qy - b.y) - (c.y - b.y) * (qx - b.x));
        const double e2 = sg * ((a.x - c.x) * (qy - c.y) - (a.y - c.y) * (qx - c.x));
        if (e0 >= 0 && e1 >= 0 && e2 >= 0) row[x] = 255;
      }
    }
  }
  return out;
}

std::vector<double> hull_coverage(const Mesh& hull, const std::vector<SilhouetteView>& views) {
  std::vector<double> out(views.size(), 1.0);
  tbb::parallel_for(size_t(0), views.size(), [&](size_t i) {
    const Image& mask = views[i].mask;
    const int W = mask.width, H = mask.height;
    if (W <= 0 || H <= 0) return;
    Camera cam = views[i].camera;
    cam.width = W, cam.height = H;
    const Image cover = mesh_mask(hull, cam);
    uint64_t sil = 0, both = 0;
    for (int y = 0; y < H; ++y) {
      const uint8_t* row = mask.row<uint8_t>(y);
      const uint8_t* c = cover.row<uint8_t>(y);
      for (int x = 0; x < W; ++x)
        if (row[x] >= 128) ++sil, both += c[x] != 0;
    }
    out[i] = sil ? double(both) / double(sil) : 1.0;
  });
  return out;
}

std::vector<CaptureFinding> check_hull_coverage(const std::vector<double>& coverage, const std::vector<std::string>& names,
                                                const ConsistencyOptions& o) {
  std::vector<size_t> low;
  for (size_t i = 0; i < coverage.size(); ++i)
    if (coverage[i] < o.min_coverage) low.push_back(i);
  if (low.empty()) return {};
  std::vector<double> sorted = coverage, pct(coverage.size());
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (size_t i = 0; i < coverage.size(); ++i) pct[i] = 100 * coverage[i];
  const bool error = median < o.error_median;
  return {{error ? FindingLevel::error : FindingLevel::warning, "inconsistent_silhouettes", low,
           "the silhouettes disagree: the hull covers only " + number_list(low, pct, "%.0f") + "% of the silhouette of " +
               name_list(low, names) +
               " (the other views carved away what these see as object: a segmentation that lost parts of the object, e.g. a "
               "light object on a light backdrop or one cut by the frame, or cameras that do not match their photos)" +
               (error ? "; the hull is a remnant of the object (give masks)" : "")}};
}

CoverageReport unseen_coverage(const Mesh& mesh, const std::vector<uint32_t>& face_view, const std::vector<Camera>& cams) {
  CoverageReport c;
  if (const auto up = ring_up(cams)) c.has_up = true, c.up = *up;
  const size_t F = mesh.triangles.size();
  c.faces = uint32_t(F);
  for (size_t f = 0; f < F; ++f) {
    const auto& t = mesh.triangles[f];
    const Vec3d a = to_double(mesh.positions[t[0]]), b = to_double(mesh.positions[t[1]]), e = to_double(mesh.positions[t[2]]);
    const Vec3d nrm = cross(b - a, e - a);
    const double area = 0.5 * length(nrm);
    c.area += area;
    if (f < face_view.size() && face_view[f] != 0) continue;
    ++c.faces_unseen;
    c.area_unseen += area;
    const double cs = c.has_up && area > 0 ? dot(nrm, c.up) / (2 * area) : 0;
    (cs < -0.5 ? c.bottom : cs > 0.5 ? c.top : c.side) += area;
  }
  if (c.area > 0) c.bottom /= c.area, c.top /= c.area, c.side /= c.area;
  return c;
}

std::string coverage_warning(const CoverageReport& c, double threshold) {
  const double u = c.unseen_fraction();
  if (!(u > threshold)) return {};
  std::string s = fmt("%.0f", 100 * u) + "% of the surface area no photo sees (" + std::to_string(c.faces_unseen) + " of " +
                  std::to_string(c.faces) + " faces";
  if (c.has_up) {
    s += "; bottom " + fmt("%.0f", 100 * c.bottom) + "%, top " + fmt("%.0f", 100 * c.top) + "%, sides " + fmt("%.0f", 100 * c.side) + "%)";
    if (c.bottom >= c.top && c.bottom >= c.side) s += ": the ring never looks from below (add photos of the object turned over)";
    else if (c.top >= c.side) s += ": the ring never looks from above (add a higher ring)";
    else s += ": concavities, occluded sides or parts outside the frames (add views of them)";
  } else {
    s += ")";
  }
  return s;
}

}  // namespace texforge
