// Per-vertex weathering degrees (parse_degree_rule, vertex_degrees) and a sample folder on disk
// (read_weather_sample).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "io/text.hpp"
#include "io/vertex_values.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

namespace fs = std::filesystem;
namespace iod = io::detail;  // the record-by-record text helpers every texforge parser uses

// "a,b,c[,d]" -> 3 or 4 finite floats; false otherwise.
bool parse_floats(std::string_view text, std::vector<float>& out) {
  out.clear();
  while (!text.empty()) {
    const size_t comma = text.find(',');
    const std::string_view part = text.substr(0, comma);
    float v = 0;
    const char* end = iod::parse_float(part.data(), part.data() + part.size(), v);
    if (!end || end != part.data() + part.size() || !std::isfinite(v)) return false;
    out.push_back(v);
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
    if (text.empty()) return false;  // a trailing comma
  }
  return true;
}

float grey_at(const Image& im, float u, float v) {
  // Bilinear, repeat wrapping, OBJ-style v (row 0 = v 1), as the renderer samples.
  const float x = u * float(im.width) - 0.5f, y = (1.f - v) * float(im.height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  auto wrap = [](long i, int n) { return int(((i % n) + n) % n); };
  auto px = [&](int xx, int yy) {
    const size_t i = size_t(xx) * size_t(im.channels);
    const int ch = im.channels >= 3 ? 3 : 1;
    float s = 0;
    for (int c = 0; c < ch; ++c) {
      float f = im.type == PixelType::u8    ? float(im.row<uint8_t>(yy)[i + size_t(c)]) / 255.f
                : im.type == PixelType::u16 ? float(im.row<uint16_t>(yy)[i + size_t(c)]) / 65535.f
                                            : im.row<float>(yy)[i + size_t(c)];
      s += f;
    }
    return s / float(ch);
  };
  const int x0 = wrap(long(fx), im.width), x1 = wrap(long(fx) + 1, im.width);
  const int y0 = wrap(long(fy), im.height), y1 = wrap(long(fy) + 1, im.height);
  const float top = px(x0, y0) * (1 - ax) + px(x1, y0) * ax, bot = px(x0, y1) * (1 - ax) + px(x1, y1) * ax;
  return top * (1 - ay) + bot * ay;
}

}  // namespace

DegreeRule parse_degree_rule(std::string_view text, const std::string& option) {
  DegreeRule r;
  const size_t colon = text.find(':');
  const std::string_view kind = text.substr(0, colon);
  const std::string_view arg = colon == std::string_view::npos ? std::string_view{} : text.substr(colon + 1);
  auto bad = [&](const std::string& why) {
    return Error(option + " '" + iod::printable(text, 80) + "': " + why);
  };
  if (kind == "radial") {
    r.kind = DegreeRule::Kind::radial;
    if (colon != std::string_view::npos) {
      std::vector<float> v;
      if (!parse_floats(arg, v) || (v.size() != 3 && v.size() != 4)) throw bad("expected radial:CX,CY,CZ[,R]");
      r.centre = Vec3f{v[0], v[1], v[2]};
      if (v.size() == 4) {
        if (!(v[3] > 0)) throw bad("the radius must be > 0");
        r.radius = v[3];
      }
    }
  } else if (kind == "axis") {
    r.kind = DegreeRule::Kind::axis;
    std::string_view a = arg;
    if (!a.empty() && (a[0] == '+' || a[0] == '-')) r.reversed = a[0] == '-', a.remove_prefix(1);
    if (a == "x") r.axis = 0;
    else if (a == "y") r.axis = 1;
    else if (a == "z") r.axis = 2;
    else throw bad("expected axis:x, axis:y, axis:z (or -x, -y, -z)");
  } else if (kind == "vertex-colors" && colon == std::string_view::npos) {
    r.kind = DegreeRule::Kind::vertex_colors;
  } else if ((kind == "texture" || kind == "values") && !arg.empty()) {
    r.kind = kind == "texture" ? DegreeRule::Kind::texture : DegreeRule::Kind::values;
    r.path = std::string(arg);
  } else {
    throw bad("expected radial[:CX,CY,CZ[,R]], axis:[-]x|y|z, vertex-colors, texture:PATH or values:PATH");
  }
  return r;
}

std::vector<float> vertex_degrees(const Mesh& mesh, const DegreeRule& rule) {
  if (mesh.triangles.empty()) throw Error("weather: the mesh has no faces");
  const size_t n = mesh.positions.size();
  std::vector<float> d(n, 0.f);
  switch (rule.kind) {
    case DegreeRule::Kind::radial: {
      const Bounds b = bounds(mesh);
      const Vec3f c = rule.centre ? *rule.centre : (b.min + b.max) * 0.5f;
      float radius = rule.radius;
      if (radius == 0)
        for (const Vec3f& p : mesh.positions) radius = std::max(radius, length(p - c));
      if (!(radius > 0)) throw Error("weather: radial degrees: every vertex is at the centre");
      for (size_t i = 0; i < n; ++i) d[i] = std::clamp(length(mesh.positions[i] - c) / radius, 0.f, 1.f);
      break;
    }
    case DegreeRule::Kind::axis: {
      float lo = INFINITY, hi = -INFINITY;
      for (const Vec3f& p : mesh.positions) lo = std::min(lo, p[rule.axis]), hi = std::max(hi, p[rule.axis]);
      if (!(hi > lo)) throw Error("weather: axis degrees: the mesh is flat along that axis");
      for (size_t i = 0; i < n; ++i) {
        const float t = (mesh.positions[i][rule.axis] - lo) / (hi - lo);
        d[i] = rule.reversed ? 1 - t : t;
      }
      break;
    }
    case DegreeRule::Kind::vertex_colors: {
      if (mesh.colors.size() != n) throw Error("weather: --degree vertex-colors: the mesh has no vertex colours");
      for (size_t i = 0; i < n; ++i) {
        const Vec4f c = mesh.colors[i];
        const float g = (c.x + c.y + c.z) / 3;
        if (!std::isfinite(g)) throw Error("weather: vertex " + std::to_string(i) + " has a colour that is not a number");
        d[i] = std::clamp(g, 0.f, 1.f);
      }
      break;
    }
    case DegreeRule::Kind::texture: {
      if (mesh.uv.empty()) throw Error(rule.path, "the mesh has no UVs to sample this degree texture at");
      const Image im = io::read_image(rule.path);
      std::vector<float> sum(n, 0.f);
      std::vector<uint32_t> cnt(n, 0);
      for (size_t f = 0; f < mesh.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k) {
          const Vec2f uv = mesh.uv.at(f, k);
          if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) continue;
          const uint32_t v = mesh.triangles[f][k];
          sum[v] += grey_at(im, uv.x, uv.y), ++cnt[v];
        }
      for (size_t i = 0; i < n; ++i) d[i] = cnt[i] ? std::clamp(sum[i] / float(cnt[i]), 0.f, 1.f) : 0.f;
      break;
    }
    case DegreeRule::Kind::values:
      d = io::read_vertex_values(rule.path, n);
      break;
  }
  return d;
}

WeatherSample read_weather_sample(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error(dir, "is not a folder (a sample from `texforge weather sample`)");
  const fs::path p(dir);
  for (const char* required : {"albedo.png", "normal.png"})
    if (!fs::exists(p / required)) throw Error(dir, std::string("has no ") + required + " (a sample from `texforge weather sample`)");
  WeatherSample s;
  s.albedo = io::read_image((p / "albedo.png").string());
  s.normal = io::read_image((p / "normal.png").string());
  if (fs::exists(p / "height.png")) s.height = io::read_image((p / "height.png").string());
  if (fs::exists(p / "degree.png")) {
    s.degree = io::read_image((p / "degree.png").string());
  } else {
    s.degree = make_image(s.albedo.width, s.albedo.height, 1, PixelType::f32, ColorSpace::linear);
  }
  return s;
}

}  // namespace texforge
