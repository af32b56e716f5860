#include "core/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace texforge {
namespace {

template <typename T>
void check_corner_attribute(const CornerAttribute<T>& a, size_t triangles, const char* name,
                            const std::string& source) {
  if (a.index.empty()) {
    return;
  }
  if (a.index.size() != triangles) {
    throw Error(source, std::string(name) + " has " + std::to_string(a.index.size()) +
                            " index triples for " + std::to_string(triangles) + " triangles");
  }
  const size_t n = a.values.size();
  for (size_t f = 0; f < a.index.size(); ++f) {
    for (uint32_t i : a.index[f]) {
      if (i >= n) {
        throw Error(source, std::string(name) + " index " + std::to_string(i) + " of triangle " +
                                std::to_string(f) + " is out of range (" + std::to_string(n) + " values)");
      }
    }
  }
}

// Values are checked whether or not a triangle refers to them: a NaN uv or normal is a broken file.
template <typename T, int N>
void check_finite(const std::vector<T>& values, const char* what, const std::string& source) {
  for (size_t i = 0; i < values.size(); ++i) {
    for (int k = 0; k < N; ++k) {
      if (!std::isfinite(values[i][k])) {
        throw Error(source, std::string(what) + " " + std::to_string(i) + " has a non-finite value");
      }
    }
  }
}

void check_per_face(size_t size, size_t triangles, const char* name, const std::string& source) {
  if (size != 0 && size != triangles) {
    throw Error(source, std::string(name) + " has " + std::to_string(size) + " entries for " +
                            std::to_string(triangles) + " triangles");
  }
}

}  // namespace

void validate(const Mesh& m, const std::string& source) {
  const size_t nv = m.positions.size();
  for (size_t v = 0; v < nv; ++v) {
    const Vec3f p = m.positions[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw Error(source, "vertex " + std::to_string(v) + " has a non-finite coordinate");
    }
  }
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    for (uint32_t i : m.triangles[f]) {
      if (i >= nv) {
        throw Error(source, "triangle " + std::to_string(f) + " refers to vertex " + std::to_string(i) +
                                ", but there are " + std::to_string(nv) + " vertices");
      }
    }
  }
  const size_t nf = m.triangles.size();
  check_corner_attribute(m.uv, nf, "uv", source);
  check_corner_attribute(m.normal, nf, "normal", source);
  check_corner_attribute(m.tangent, nf, "tangent", source);
  check_finite<Vec2f, 2>(m.uv.values, "texture coordinate", source);
  check_finite<Vec3f, 3>(m.normal.values, "normal", source);
  check_finite<Vec4f, 4>(m.colors, "vertex colour", source);
  if (!m.colors.empty() && m.colors.size() != nv) {
    throw Error(source, "colors has " + std::to_string(m.colors.size()) + " entries for " +
                            std::to_string(nv) + " vertices");
  }
  check_per_face(m.face_segment.size(), nf, "face_segment", source);
  check_per_face(m.face_chart.size(), nf, "face_chart", source);
  for (int32_t s : m.face_segment) {
    if (s < 0 || static_cast<size_t>(s) >= m.segments.size()) {
      throw Error(source, "face segment id " + std::to_string(s) + " is out of range");
    }
  }
  for (const Segment& s : m.segments) {
    if (s.material < -1 || s.material >= static_cast<int32_t>(m.materials.size())) {
      throw Error(source, "segment '" + s.name + "' refers to a missing material");
    }
  }
  const auto nt = static_cast<int32_t>(m.textures.size());
  for (const Material& mat : m.materials) {
    for (int32_t t : {mat.base_color_texture, mat.normal_texture, mat.bump_texture, mat.occlusion_texture,
                      mat.metallic_roughness_texture, mat.emissive_texture}) {
      if (t < -1 || t >= nt) {
        throw Error(source, "material '" + mat.name + "' refers to a missing texture");
      }
    }
  }
}

Bounds bounds(const Mesh& m) {
  constexpr float inf = std::numeric_limits<float>::infinity();
  Bounds b{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (const Vec3f& p : m.positions) {
    for (int k = 0; k < 3; ++k) {
      b.min[k] = std::min(b.min[k], p[k]);
      b.max[k] = std::max(b.max[k], p[k]);
    }
  }
  return b;
}

double triangle_area(const Mesh& m, size_t f) {
  const Tri& t = m.triangles[f];
  const Vec3d a = to_double(m.positions[t[0]]);
  const Vec3d e1 = to_double(m.positions[t[1]]) - a;
  const Vec3d e2 = to_double(m.positions[t[2]]) - a;
  return 0.5 * length(cross(e1, e2));
}

}  // namespace texforge
