// Read speed of texforge's PLY and STL readers against assimp (Debian libassimp-dev) on a
// generated torus of >= 1M triangles, and on any extra files named.
// Usage: ply_stl_read_bench [DIR] [RUNS] [FILE.ply|FILE.stl ...]
// Both sides read from a file in the page cache (the first, unmeasured run warms it); the time is
// the best of RUNS, in thread CPU time. assimp runs with no post-processing (it does not weld STL corners) and, for
// STL, once more with aiProcess_JoinIdenticalVertices, which gives the welded mesh texforge returns.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <time.h>

#include "io/io.hpp"

using namespace texforge;

namespace {

Mesh torus(uint32_t nu, uint32_t nv) {
  Mesh m;
  m.positions.reserve(size_t(nu) * nv);
  for (uint32_t i = 0; i < nu; ++i) {
    for (uint32_t j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      const double r = 1 + 0.3 * std::cos(v);
      m.positions.push_back({float(r * std::cos(u)), float(r * std::sin(u)), float(0.3 * std::sin(v))});
    }
  }
  auto id = [&](uint32_t i, uint32_t j) { return (i % nu) * nv + (j % nv); };
  for (uint32_t i = 0; i < nu; ++i) {
    for (uint32_t j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

// Thread CPU time: both readers are single-threaded, and on a shared machine wall time mostly
// measures the neighbours.
double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double best_ms(int runs, const std::function<void()>& f) {
  f();  // warm the page cache and the allocator
  double best = 1e30;
  for (int r = 0; r < runs; ++r) {
    const double t0 = cpu_ms();
    f();
    best = std::min(best, cpu_ms() - t0);
  }
  return best;
}

void compare(const std::string& label, const std::string& path, int runs, unsigned assimp_flags, size_t tris) {
  size_t ours_v = 0, theirs_v = 0;
  const double ours = best_ms(runs, [&] { ours_v = io::read_mesh(path).positions.size(); });
  const double theirs = best_ms(runs, [&] {
    Assimp::Importer imp;
    const aiScene* s = imp.ReadFile(path, assimp_flags);
    if (!s || !s->mNumMeshes) {
      std::fprintf(stderr, "assimp failed on %s: %s\n", path.c_str(), imp.GetErrorString());
      std::exit(1);
    }
    theirs_v = s->mMeshes[0]->mNumVertices;
  });
  std::printf("%-28s %9zu tris  texforge %8.1f ms (%zu v)  assimp %8.1f ms (%zu v)  speedup %.2fx\n", label.c_str(), tris,
              ours, ours_v, theirs, theirs_v, theirs / ours);
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path dir = argc > 1 ? argv[1] : std::filesystem::temp_directory_path() / "texforge-ply-stl-bench";
  const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  std::filesystem::create_directories(dir);
  const Mesh m = torus(1000, 520);  // 1,040,000 triangles, 520,000 vertices
  const std::string ply = (dir / "torus.ply").string(), ply_ascii = (dir / "torus_ascii.ply").string();
  const std::string stl = (dir / "torus.stl").string();
  io::write_mesh(m, ply);
  io::WriteOptions ascii;
  ascii.binary = false;
  io::write_mesh(m, ply_ascii, ascii);
  io::write_mesh(m, stl);
  const size_t n = m.triangles.size();
  compare("binary PLY", ply, runs, 0, n);
  compare("ascii PLY", ply_ascii, runs, 0, n);
  compare("binary STL", stl, runs, 0, n);
  // assimp's JoinIdenticalVertices also compares the per-corner facet normals, so it does not
  // reach the positional weld (and takes about 20x longer); shown for scale when RUNS > 100.
  if (runs > 100) compare("binary STL (assimp welds)", stl, runs, aiProcess_JoinIdenticalVertices, n);
  for (int i = 3; i < argc; ++i) {
    const size_t tris = io::read_mesh(argv[i]).triangles.size();
    compare(std::filesystem::path(argv[i]).filename().string(), argv[i], runs, 0, tris);
  }
  return 0;
}
