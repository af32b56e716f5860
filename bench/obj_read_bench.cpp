// OBJ read time: texforge vs tinyobjloader vs assimp, each loading the same file from disk
// (file read included), best of N runs. Usage: obj_read_bench FILE.obj [runs=5]
// Writes a generated test file with: obj_read_bench --tile SRC.obj N OUT.obj (N x N copies of SRC,
// with per-vertex uv and normal corners, so every library parses v, vt, vn and v/vt/vn faces).
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"

using Clock = std::chrono::steady_clock;

// Thread CPU time (kernel time included): robust on a loaded machine, where wall time is not.
static double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

struct Timing {
  double wall = 1e30, cpu = 1e30;
};

static Timing best_ms(int runs, const std::function<size_t()>& f, size_t& tris) {
  Timing best;
  for (int i = 0; i < runs; ++i) {
    const double c0 = cpu_ms();
    const auto t0 = Clock::now();
    tris = f();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    best.wall = std::min(best.wall, ms);
    best.cpu = std::min(best.cpu, cpu_ms() - c0);
  }
  return best;
}

static int tile(const char* src, int n, const char* out_path) {
  const texforge::Mesh m = texforge::io::read_mesh(src);
  texforge::Bounds b = texforge::bounds(m);
  const float dx = (b.max.x - b.min.x) * 1.1f, dy = (b.max.y - b.min.y) * 1.1f;
  std::ofstream out(out_path, std::ios::binary);
  char buf[256];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (const auto& p : m.positions) {
        out.write(buf, std::snprintf(buf, sizeof buf, "v %.6f %.6f %.6f\n", p.x + i * dx, p.y + j * dy, p.z));
      }
  for (int i = 0; i < n * n; ++i)
    for (const auto& p : m.positions) {
      out.write(buf, std::snprintf(buf, sizeof buf, "vt %.6f %.6f\n", (p.x - b.min.x) / dx, (p.y - b.min.y) / dy));
    }
  for (int i = 0; i < n * n; ++i)
    for (size_t v = 0; v < m.positions.size(); ++v) {
      out.write(buf, std::snprintf(buf, sizeof buf, "vn %.6f %.6f %.6f\n", 0.0, 0.6, 0.8));
    }
  for (int k = 0; k < n * n; ++k) {
    const size_t o = k * m.positions.size() + 1;
    for (const auto& t : m.triangles) {
      out.write(buf, std::snprintf(buf, sizeof buf, "f %zu/%zu/%zu %zu/%zu/%zu %zu/%zu/%zu\n", t[0] + o, t[0] + o, t[0] + o,
                                   t[1] + o, t[1] + o, t[1] + o, t[2] + o, t[2] + o, t[2] + o));
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    if (argc == 5 && std::string(argv[1]) == "--tile") return tile(argv[2], std::atoi(argv[3]), argv[4]);
    if (argc < 2) {
      std::fprintf(stderr, "usage: obj_read_bench FILE.obj [runs]\n");
      return 2;
    }
    const std::string path = argv[1];
    const int runs = argc > 2 ? std::atoi(argv[2]) : 5;
    size_t t_tf = 0, t_tiny = 0, t_ai = 0;
    const Timing tf = best_ms(runs, [&] { return texforge::io::read_mesh(path).triangles.size(); }, t_tf);
    const Timing tiny = best_ms(runs, [&] {
      tinyobj::attrib_t attrib;
      std::vector<tinyobj::shape_t> shapes;
      std::vector<tinyobj::material_t> materials;
      std::string warn, err;
      if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, path.c_str(), nullptr, true)) std::abort();
      size_t n = 0;
      for (auto& s : shapes) n += s.mesh.num_face_vertices.size();
      return n;
    }, t_tiny);
    const Timing ai = best_ms(runs, [&] {
      Assimp::Importer imp;
      const aiScene* s = imp.ReadFile(path, aiProcess_Triangulate);
      if (!s) std::abort();
      size_t n = 0;
      for (unsigned i = 0; i < s->mNumMeshes; ++i) n += s->mMeshes[i]->mNumFaces;
      return n;
    }, t_ai);
    // Parse only (file already in memory): what the reader itself costs, without read_file's copy.
    const std::vector<char> bytes = texforge::read_file(path);
    const std::string dir = std::filesystem::path(path).parent_path().string();
    size_t t_mem = 0;
    const Timing mem = best_ms(runs, [&] {
      return texforge::io::read_mesh(std::string_view(bytes.data(), bytes.size()), texforge::io::MeshFormat::obj,
                                     {path, dir.empty() ? "." : dir}).triangles.size();
    }, t_mem);
    std::printf("%s: %zu triangles, best of %d runs (wall ms / thread cpu ms)\n", path.c_str(), t_tf, runs);
    std::printf("  texforge       %8.1f / %8.1f\n", tf.wall, tf.cpu);
    std::printf("  (parse only    %8.1f / %8.1f  from bytes already in memory)\n", mem.wall, mem.cpu);
    std::printf("  tinyobjloader  %8.1f / %8.1f  (%zu tris)  ratio %.2fx / %.2fx\n", tiny.wall, tiny.cpu, t_tiny,
                tiny.wall / tf.wall, tiny.cpu / tf.cpu);
    std::printf("  assimp         %8.1f / %8.1f  (%zu tris)  ratio %.2fx / %.2fx\n", ai.wall, ai.cpu, t_ai,
                ai.wall / tf.wall, ai.cpu / tf.cpu);
    {
      // Same data? Positions and triangle corners against tinyobjloader's.
      const texforge::Mesh m = texforge::io::read_mesh(path);
      tinyobj::attrib_t attrib;
      std::vector<tinyobj::shape_t> shapes;
      std::vector<tinyobj::material_t> materials;
      std::string warn, err;
      tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, path.c_str(), nullptr, true);
      size_t value_diff = 0, index_diff = 0, f = 0;
      for (size_t i = 0; i < std::min(attrib.vertices.size(), m.positions.size() * 3); ++i) {
        value_diff += attrib.vertices[i] != m.positions[i / 3][int(i % 3)];
      }
      for (const auto& s : shapes) {
        for (size_t k = 0; k + 2 < s.mesh.indices.size() && f < m.triangles.size(); k += 3, ++f) {
          for (int c = 0; c < 3; ++c) index_diff += uint32_t(s.mesh.indices[k + c].vertex_index) != m.triangles[f][c];
        }
      }
      std::printf("  check vs tinyobjloader: %zu of %zu position values and %zu corner indices differ\n", value_diff,
                  attrib.vertices.size(), index_diff);
    }
    std::printf("  speed-up over the faster peer: %.2fx wall, %.2fx cpu\n", std::min(tiny.wall, ai.wall) / tf.wall,
                std::min(tiny.cpu, ai.cpu) / tf.cpu);
  } catch (const texforge::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
