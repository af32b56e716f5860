// decimate IN OUT.obj FACES: simplifies a triangle mesh to about FACES triangles with
// meshoptimizer (meshopt_simplify, edge collapses under a quadric error; topology kept), drops
// unreferenced vertices and writes positions + triangles only. Used by bench/unwrap.sh to make the
// issue's "4,500 faces" cases. If the topology-preserving collapse stalls above 1.1 x FACES
// (locked borders, tiny features) the result is written anyway and the count is printed, so the
// benchmark reports what it actually unwrapped.
#include <meshoptimizer.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

#include "io/io.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: decimate IN OUT.obj FACES\n");
    return 2;
  }
  try {
    texforge::Mesh in = texforge::io::read_mesh(argv[1]);
    const size_t target = size_t(std::strtoul(argv[3], nullptr, 10));
    std::vector<unsigned> idx;
    idx.reserve(in.triangles.size() * 3);
    for (const texforge::Tri& t : in.triangles) idx.insert(idx.end(), t.begin(), t.end());
    std::vector<unsigned> out(idx.size());
    float err = 0;
    // target_error is relative to the mesh extent; 1.0 lets the face count decide.
    const size_t n = meshopt_simplify(out.data(), idx.data(), idx.size(), &in.positions[0][0], in.positions.size(),
                                      sizeof(in.positions[0]), target * 3, 1.0f, 0, &err);
    out.resize(n);
    std::vector<unsigned> remap(in.positions.size(), ~0u);
    texforge::Mesh m;
    for (unsigned& v : out) {
      if (remap[v] == ~0u) remap[v] = unsigned(m.positions.size()), m.positions.push_back(in.positions[v]);
      v = remap[v];
    }
    for (size_t i = 0; i < n; i += 3) m.triangles.push_back({out[i], out[i + 1], out[i + 2]});
    texforge::io::write_mesh(m, argv[2]);
    std::printf("%zu -> %zu triangles, %zu vertices, error %.4g\n", in.triangles.size(), m.triangles.size(),
                m.positions.size(), double(err));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decimate: %s\n", e.what());
    return 1;
  }
}
