// UV layout pictures and checker textures (OpenCV drawing into texforge Images).
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.hpp"
#include "topology/topology.hpp"
#include "unwrap/unwrap.hpp"

namespace texforge {
namespace {

cv::Scalar palette(uint32_t i) {  // well-separated light colours (golden-angle hues)
  const double h = std::fmod(i * 137.508, 360.0) / 60.0;
  const double x = 1 - std::abs(std::fmod(h, 2.0) - 1);
  double r = 0, g = 0, b = 0;
  switch (int(h)) {
    case 0: r = 1, g = x; break;
    case 1: r = x, g = 1; break;
    case 2: g = 1, b = x; break;
    case 3: g = x, b = 1; break;
    case 4: r = x, b = 1; break;
    default: r = 1, b = x; break;
  }
  return {90 + 150 * r, 90 + 150 * g, 90 + 150 * b};
}

Image to_image(const cv::Mat& m) {
  const int ch = m.channels();
  Image img = make_image(m.cols, m.rows, ch, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < m.rows; ++y) std::copy_n(m.ptr<uint8_t>(y), size_t(m.cols) * ch, img.row<uint8_t>(y));
  return img;
}

cv::Scalar with_alpha(cv::Scalar c, double a) { return {c[0], c[1], c[2], a}; }

}  // namespace

Image draw_uv_layout(const Mesh& mesh, int size, const LayoutOptions& options) {
  if (mesh.uv.empty()) throw Error("mesh has no UVs to draw");
  if (size < 16 || size > 16384) throw Error("layout size must be between 16 and 16384 pixels");
  // BGRA throughout; the opaque variant is white with alpha 255 and drops alpha at the end.
  const bool clear = options.transparent;
  cv::Mat img(size, size, CV_8UC4, clear ? cv::Scalar(0, 0, 0, 0) : cv::Scalar(255, 255, 255, 255));
  const double fill_alpha = clear ? 96 : 255;
  const int shift = 4;  // sub-pixel precision for OpenCV's drawing
  auto pt = [&](Vec2f uv) {
    return cv::Point(int(std::lround(uv.x * size * (1 << shift))), int(std::lround((1 - uv.y) * size * (1 << shift))));
  };
  const Topology topo = build_topology(mesh);
  std::vector<uint32_t> chart;
  if (mesh.face_chart.empty()) uv_chart_count(mesh, topo, &chart);
  const bool by_segment = !mesh.face_segment.empty();
  std::map<int32_t, std::pair<cv::Point2d, double>> centres;  // segment -> weighted UV centre
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const uint32_t key = by_segment ? uint32_t(mesh.face_segment[f])
                                    : (mesh.face_chart.empty() ? chart[f] : uint32_t(mesh.face_chart[f]));
    cv::Point p[3];
    for (int c = 0; c < 3; ++c) p[c] = pt(mesh.uv.at(f, c));
    cv::fillConvexPoly(img, p, 3, with_alpha(palette(key), fill_alpha), cv::LINE_8, shift);
    if (by_segment) {
      const Vec2f a = mesh.uv.at(f, 0), b = mesh.uv.at(f, 1), c = mesh.uv.at(f, 2);
      const double area = std::abs(double(b.x - a.x) * (c.y - a.y) - double(c.x - a.x) * (b.y - a.y));
      auto& [centre, weight] = centres[mesh.face_segment[f]];
      centre += cv::Point2d((a.x + b.x + c.x) / 3.0, (a.y + b.y + c.y) / 3.0) * area;
      weight += area;
    }
  }
  // Triangle wireframe (each shared edge once), then chart outlines: edges without a neighbour
  // sharing both UV indices.
  if (options.wireframe)
    for (size_t f = 0; f < mesh.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c) {
        const uint32_t o = topo.opposite[3 * f + c];
        if (o != kNone && o / 3 < f) continue;
        const uint32_t a = mesh.uv.index[f][c], b = mesh.uv.index[f][(c + 1) % 3];
        cv::line(img, pt(mesh.uv.values[a]), pt(mesh.uv.values[b]), cv::Scalar(60, 60, 60, 160), 1, cv::LINE_AA, shift);
      }
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const uint32_t o = topo.opposite[3 * f + c];
      const uint32_t a = mesh.uv.index[f][c], b = mesh.uv.index[f][(c + 1) % 3];
      bool seam = o == kNone;
      if (!seam) {
        const uint32_t g = o / 3, d = o % 3;
        seam = mesh.uv.index[g][d] != b || mesh.uv.index[g][(d + 1) % 3] != a;
      }
      if (seam) cv::line(img, pt(mesh.uv.values[a]), pt(mesh.uv.values[b]), cv::Scalar(0, 0, 0, 255), clear ? 2 : 1, cv::LINE_AA, shift);
    }
  const double scale = std::max(0.4, size / 2048.0);
  for (const auto& [seg, cw] : centres) {
    if (!(cw.second > 0) || size_t(seg) >= mesh.segments.size()) continue;
    const cv::Point2d c = cw.first / cw.second;
    const std::string& name = mesh.segments[size_t(seg)].name;
    int base = 0;
    const cv::Size ts = cv::getTextSize(name, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    const cv::Point at(int(c.x * size) - ts.width / 2, int((1 - c.y) * size) + ts.height / 2);
    cv::putText(img, name, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255, 255), 4, cv::LINE_AA);
    cv::putText(img, name, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0, 255), 1, cv::LINE_AA);
  }
  cv::Mat rgb;
  cv::cvtColor(img, rgb, clear ? cv::COLOR_BGRA2RGBA : cv::COLOR_BGRA2RGB);
  return to_image(rgb);
}

Image checker_texture(int size, int squares) {
  if (size < 2 || size > 16384) throw Error("checker size must be between 2 and 16384 pixels");
  squares = std::clamp(squares, 1, size);
  Image img = make_image(size, size, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < size; ++y) {
    uint8_t* row = img.row<uint8_t>(y);
    for (int x = 0; x < size; ++x) {
      const int cx = x * squares / size, cy = y * squares / size;
      const bool dark = (cx + cy) % 2;
      // A ramp (red across, blue down) shows orientation; dark squares show stretch.
      const double r = double(x) / size, b = double(y) / size;
      const double k = dark ? 0.35 : 1.0;
      row[3 * x + 0] = uint8_t(std::lround(255 * k * (0.5 + 0.5 * r)));
      row[3 * x + 1] = uint8_t(std::lround(255 * k * 0.8));
      row[3 * x + 2] = uint8_t(std::lround(255 * k * (0.5 + 0.5 * b)));
    }
  }
  return img;
}

}  // namespace texforge
