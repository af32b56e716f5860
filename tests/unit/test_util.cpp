#include "test_util.hpp"

#include "core/tangents.hpp"
#include "io/io.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <unistd.h>

namespace texforge::test {

std::string shared_data(const std::string& rel) {
  const std::filesystem::path p = std::filesystem::path(TEXFORGE_SHARED_DATA) / rel;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

std::filesystem::path temp_dir(const std::string& name) {
  static std::atomic<int> n{0};
  const auto p = std::filesystem::temp_directory_path() /
                 ("texforge-test-" + std::to_string(::getpid()) + "-" + std::to_string(n++) + "-" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

Mesh cube() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                 {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  return m;
}

Mesh icosphere(int level, float r) {
  const float t = (1.f + std::sqrt(5.f)) / 2.f;
  Mesh m;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.positions.push_back((m.positions[a] + m.positions[b]) * 0.5f);
      return mid[key] = uint32_t(m.positions.size() - 1);
    };
    std::vector<Tri> next;
    for (const Tri& f : m.triangles) {
      const uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    m.triangles = std::move(next);
  }
  for (Vec3f& p : m.positions) p = normalized(p) * r;
  return m;
}

Mesh textured_sphere(int texture_side) {
  Mesh m = test::icosphere(2, 2.f);
  for (Vec3f& p : m.positions) p = {p.x + 10.f, p.y - 3.f, p.z + 0.5f};  // off-origin
  m.uv.index = m.triangles;
  for (const Vec3f& p : m.positions) {
    const float u = 0.5f + std::atan2(p.z - 0.5f, p.x - 10.f) / float(2 * M_PI);
    const float v = 0.5f + std::asin(std::clamp((p.y + 3.f) / 2.f, -1.f, 1.f)) / float(M_PI);
    m.uv.values.push_back({u, v});
  }
  compute_normals(m);
  Image img = make_image(texture_side, texture_side, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < texture_side; ++y)
    for (int x = 0; x < texture_side; ++x)
      for (int c = 0; c < 3; ++c) img.row<uint8_t>(y)[x * 3 + c] = uint8_t(((x / 8 + y / 8) % 2) ? 200 : 40 + 50 * c);
  Texture t;
  t.mime_type = "image/png";
  t.data = io::encode_image(img, "png");
  m.textures.push_back(t);
  Material mat;
  mat.base_color_texture = 0;
  m.materials.push_back(mat);
  return m;
}

}  // namespace texforge::test
