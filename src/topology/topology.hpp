// Topology: connectivity of a triangle mesh, built on demand from Mesh::triangles.
//
// Flat arrays only. Corner `h = 3*f + c` of face f is also the half-edge from corner c to corner
// c+1 of that face. An undirected edge used by exactly two faces with opposite directions is
// manifold and links its two half-edges through `opposite`; every other half-edge has
// opposite == kNone (boundary edges: one face; non-manifold edges: three or more; misoriented:
// two faces using the edge in the same direction).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace texforge {

inline constexpr uint32_t kNone = 0xffffffffu;

struct Topology {
  uint32_t vertex_count = 0;
  uint32_t face_count = 0;

  std::vector<std::array<uint32_t, 2>> edges;  // undirected, a < b, sorted
  std::vector<uint32_t> edge_faces;            // number of faces using each edge
  std::vector<uint32_t> corner_edge;           // per half-edge: its undirected edge
  std::vector<uint32_t> opposite;              // per half-edge: manifold twin or kNone

  // One-ring in compressed rows: the faces around vertex v are
  // vertex_faces[vertex_face_offsets[v] .. vertex_face_offsets[v+1]).
  std::vector<uint32_t> vertex_face_offsets;
  std::vector<uint32_t> vertex_faces;

  // Vertex-connected components over faces; unreferenced vertices belong to none (kNone).
  uint32_t component_count = 0;
  std::vector<uint32_t> face_component;
  std::vector<uint32_t> vertex_component;

  // Closed loops of boundary half-edges, each as its sequence of vertices.
  std::vector<std::vector<uint32_t>> boundary_loops;

  std::vector<uint32_t> nonmanifold_edges;     // edge ids with three or more faces
  std::vector<uint32_t> nonmanifold_vertices;  // vertices whose faces form more than one fan
  std::vector<uint32_t> misoriented_edges;     // two faces, same direction
};

// Builds the connectivity. Triangles with a repeated vertex index are kept but contribute no
// edges between equal vertices. Precondition: indices < vertex_count (validate() checks it).
Topology build_topology(const std::vector<Tri>& triangles, uint32_t vertex_count);
inline Topology build_topology(const Mesh& m) { return build_topology(m.triangles, uint32_t(m.positions.size())); }

struct ComponentStats {
  uint32_t faces = 0, vertices = 0, edges = 0, boundary_loops = 0;
  int64_t euler = 0;       // V - E + F
  bool manifold = true;    // no non-manifold edge or vertex
  bool orientable = true;  // faces can be oriented consistently (checked on manifold edges)
  bool closed = true;      // no boundary edge
  // Genus from chi = 2 - 2g - b (orientable) or chi = 2 - g - b (non-orientable, g crosscaps);
  // -1 when the component is not manifold, where genus is undefined.
  int64_t genus = 0;
};
std::vector<ComponentStats> component_stats(const Topology& topo);

// Neighbouring vertices of v (the one-ring), sorted and unique.
std::vector<uint32_t> vertex_neighbors(const Topology& topo, const std::vector<Tri>& triangles, uint32_t v);

// Vertices not referenced by any triangle.
uint32_t unreferenced_vertex_count(const Topology& topo);

struct FaceDefects {
  uint32_t degenerate = 0;  // repeated index or zero area
  uint32_t duplicate = 0;   // same vertex set as an earlier face (any order)
};
FaceDefects face_defects(const Mesh& mesh);

// Charts of the UV layout: faces connected through edges whose two sides share both UV indices.
// Returns the chart count (0 without UVs); fills face_chart if given.
uint32_t uv_chart_count(const Mesh& mesh, const Topology& topo, std::vector<uint32_t>* face_chart = nullptr);

}  // namespace texforge
