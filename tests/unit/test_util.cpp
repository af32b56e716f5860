#include "test_util.hpp"

#include <atomic>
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

}  // namespace texforge::test
