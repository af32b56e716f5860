// Compares texforge::compute_tangents with Blender's MikkTSpace tangents dumped by
// bench/blender_tangents.py, on exactly the same corner positions, normals and uvs.
//
//   tangents_compare DUMP.txt            -> per-corner angle and sign agreement, one JSON line
//   tangents_compare DUMP.txt COPIES     -> also times compute_normals and compute_tangents (best
//                                           of 5, wall and CPU) on COPIES translated copies of the dump's mesh
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/tangents.hpp"

using namespace texforge;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Process CPU seconds: unlike wall time, not inflated when other work takes the cores.
double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: tangents_compare DUMP.txt [COPIES]\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  Mesh m;
  std::vector<Vec3f> ref_t;
  std::vector<float> ref_s;
  std::vector<uint32_t> corner_vertex;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Vec3f p;
      s >> p.x >> p.y >> p.z;
      m.positions.push_back(p);
    } else if (tag == "c") {
      uint32_t v;
      Vec2f uv;
      Vec3f n, t;
      float sign;
      s >> v >> uv.x >> uv.y >> n.x >> n.y >> n.z >> t.x >> t.y >> t.z >> sign;
      corner_vertex.push_back(v);
      m.uv.values.push_back(uv);
      m.normal.values.push_back(n);
      ref_t.push_back(t);
      ref_s.push_back(sign);
    }
  }
  const size_t nf = corner_vertex.size() / 3;
  for (size_t f = 0; f < nf; ++f) {
    m.triangles.push_back({corner_vertex[3 * f], corner_vertex[3 * f + 1], corner_vertex[3 * f + 2]});
    const auto c = static_cast<uint32_t>(3 * f);
    m.uv.index.push_back({c, c + 1, c + 2});
  }
  m.normal.index = m.uv.index;
  validate(m, argv[1]);
  const auto t0 = std::chrono::steady_clock::now();
  compute_tangents(m);
  const double secs = seconds_since(t0);

  size_t over_001 = 0, over_1 = 0, sign_diff = 0, ref_degenerate = 0;
  double worst = 0, sum = 0;
  for (size_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      const Vec4f t = m.tangent.at(f, c);
      const Vec3d a{t.x, t.y, t.z}, b = to_double(ref_t[3 * f + c]);
      if (!(length(b) > 0.5)) {  // MikkTSpace gave no tangent here (we give a perpendicular)
        ++ref_degenerate;
        continue;
      }
      const double deg = std::atan2(length(cross(a, b)), dot(a, b)) * 180.0 / 3.141592653589793;
      worst = std::max(worst, deg);
      sum += deg;
      over_001 += deg > 0.01;
      over_1 += deg > 1.0;
      sign_diff += (t.w < 0) != (ref_s[3 * f + c] < 0);
    }
  }
  const size_t nc = 3 * nf - ref_degenerate;
  std::printf("{\"dump\": \"%s\", \"triangles\": %zu, \"corners_compared\": %zu, \"reference_zero\": %zu, "
              "\"max_deg\": %.6f, \"mean_deg\": %.2e, \"over_0.01deg\": %zu, \"over_1deg\": %zu, "
              "\"sign_mismatch\": %zu, \"tangent_values\": %zu, \"seconds\": %.4f}\n",
              argv[1], nf, nc, ref_degenerate, worst, nc ? sum / nc : 0.0, over_001, over_1, sign_diff,
              m.tangent.values.size(), secs);
  if (argc == 3) {
    // The mesh COPIES times side by side (positions shifted, uv/normal values shared).
    const int copies = std::atoi(argv[2]);
    Mesh big;
    float width = 0;
    for (const Vec3f& p : m.positions) width = std::max(width, 2.f * std::fabs(p.x) + 1.f);
    for (int k = 0; k < copies; ++k) {
      const auto off = static_cast<uint32_t>(big.positions.size());
      for (const Vec3f& p : m.positions) big.positions.push_back({p.x + k * width, p.y, p.z});
      for (Tri t : m.triangles) big.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
      big.uv.index.insert(big.uv.index.end(), m.uv.index.begin(), m.uv.index.end());
    }
    big.uv.values = m.uv.values;
    big.normal.values = m.normal.values;
    big.normal.index = big.uv.index;
    double best_n = 1e9, best_t = 1e9, cpu_n = 1e9, cpu_t = 1e9;
    for (int r = 0; r < 5; ++r) {
      Mesh a = big;
      auto t1 = std::chrono::steady_clock::now();
      double c1 = cpu_seconds();
      compute_tangents(a);
      best_t = std::min(best_t, seconds_since(t1));
      cpu_t = std::min(cpu_t, cpu_seconds() - c1);
      t1 = std::chrono::steady_clock::now();
      c1 = cpu_seconds();
      compute_normals(a);
      best_n = std::min(best_n, seconds_since(t1));
      cpu_n = std::min(cpu_n, cpu_seconds() - c1);
    }
    std::printf("{\"copies\": %d, \"triangles\": %zu, \"compute_tangents_s\": %.4f, \"compute_tangents_cpu_s\": %.4f, "
                "\"compute_normals_s\": %.4f, \"compute_normals_cpu_s\": %.4f}\n",
                copies, big.triangles.size(), best_t, cpu_t, best_n, cpu_n);
  }
  return over_1 == 0 && sign_diff == 0 ? 0 : 1;
}
