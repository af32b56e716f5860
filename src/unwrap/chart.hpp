// DiskChart: a piece of a mesh proven to be a topological disk, the input of every flattening
// method. Internal to unwrap/.
//
// Only DiskChart::build() makes one, and it checks what the methods rely on: the faces are
// connected through manifold, consistently oriented edges; every local vertex has a single fan of
// faces (a non-manifold mesh vertex becomes one local vertex per fan); there is exactly one
// boundary loop; V - E + F == 1. Positions are in double precision.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "core/mesh.hpp"
#include "topology/topology.hpp"

namespace texforge::unwrap_impl {

class DiskChart {
 public:
  // The chart of `faces` (indices into mesh.triangles; distinct). nullopt when they do not form a
  // disk. Faces are joined only across edges with topo.opposite != kNone whose both faces are in
  // `faces`; every other edge of a chart face is a boundary of the chart.
  // `cuts` (sorted mesh half-edge ids 3f+c, either half of a pair) are edges cut open inside the
  // chart: a cylinder with a cut from one boundary loop to the other is a disk.
  static std::optional<DiskChart> build(const Mesh& mesh, const Topology& topo, std::span<const uint32_t> faces,
                                        std::span<const uint32_t> cuts = {});

  uint32_t vertex_count() const { return uint32_t(positions_.size()); }
  uint32_t face_count() const { return uint32_t(triangles_.size()); }
  const std::vector<Vec3d>& positions() const { return positions_; }
  const std::vector<Tri>& triangles() const { return triangles_; }   // local vertex ids, CCW
  // Half-edge h = 3f + c runs from corner c to corner c+1 of local face f; its twin or kNone.
  const std::vector<uint32_t>& opposite() const { return opposite_; }
  // The boundary loop in walking order: the chart lies to the left (CCW for a map that keeps the
  // surface's orientation).
  const std::vector<uint32_t>& boundary() const { return boundary_; }
  bool on_boundary(uint32_t v) const { return on_boundary_[v] != 0; }
  uint32_t mesh_vertex(uint32_t v) const { return mesh_vertex_[v]; }
  uint32_t mesh_face(uint32_t f) const { return mesh_face_[f]; }
  // Per local vertex, the faces around it (CSR, like Topology::vertex_faces).
  const std::vector<uint32_t>& vertex_face_offsets() const { return vf_offsets_; }
  const std::vector<uint32_t>& vertex_faces() const { return vf_; }
  double area() const { return area_; }  // total 3D area

 private:
  DiskChart() = default;
  std::vector<Vec3d> positions_;
  std::vector<Tri> triangles_;
  std::vector<uint32_t> opposite_;
  std::vector<uint32_t> boundary_;
  std::vector<uint8_t> on_boundary_;
  std::vector<uint32_t> mesh_vertex_, mesh_face_;
  std::vector<uint32_t> vf_offsets_, vf_;
  double area_ = 0;
};

// Interior angles of every corner (3 per face, corner c at vertex triangles[f][c]), in radians.
std::vector<double> corner_angles(const DiskChart& chart);

// Cotangent of every corner angle, clamped to [-1e4, 1e4] so slivers stay finite.
std::vector<double> corner_cotangents(const DiskChart& chart);

}  // namespace texforge::unwrap_impl
