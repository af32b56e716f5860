#include "unwrap/surface.hpp"

#include <unordered_map>

#include "unwrap/chart.hpp"
#include "unwrap/flatten.hpp"
#include "unwrap/validity.hpp"

namespace texforge {

using namespace unwrap_impl;

std::vector<std::array<Vec2d, 3>> flatten_faces(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces,
                                                FlattenMethod method) {
  if (faces.empty()) return {};
  std::optional<DiskChart> chart = DiskChart::build(mesh, topo, faces);
  if (!chart) return {};
  FlattenOptions fo;
  fo.method = method;
  UV uv = flatten(*chart, fo);
  auto good = [&](const UV& m) { return m.size() == chart->vertex_count() && check_chart(*chart, m).injective(); };
  if (!good(uv)) {
    uv = lscm(*chart);
    if (!good(uv)) return {};
  }
  normalize_area(*chart, uv);
  std::unordered_map<uint32_t, uint32_t> slot;
  slot.reserve(faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i) slot[faces[i]] = i;
  std::vector<std::array<Vec2d, 3>> out(faces.size());
  for (uint32_t lf = 0; lf < chart->face_count(); ++lf) {
    const Tri& t = chart->triangles()[lf];
    const uint32_t mf = chart->mesh_face(lf);
    // The chart keeps each face's corner order, so corner c of the local face is corner c of the mesh face.
    out[slot.at(mf)] = {uv[t[0]], uv[t[1]], uv[t[2]]};
  }
  return out;
}

}  // namespace texforge
