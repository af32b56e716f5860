// Ray casting against a triangle mesh (Embree 3, robust mode), behind a plain interface so that
// Embree's headers stay in one .cpp. Thread-safe: any number of threads may cast concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "core/mesh.hpp"

namespace texforge {

class RayCaster {
 public:
  // Builds the BVH over mesh.positions / mesh.triangles (copied). Throws texforge::Error if
  // Embree fails (e.g. out of memory).
  // BVH build quality: `medium` (SAH, Embree's default) traces fastest; `fast` (Morton codes)
  // builds ~3x faster and traces a little slower, which pays when a mesh gets few rays per
  // triangle (a one-shot bake of a multi-million-triangle scan). Hits are the same either way up
  // to ties between triangles at equal distance.
  enum class Build : uint8_t { medium, fast };
  explicit RayCaster(const Mesh& mesh, Build build = Build::medium);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  static constexpr uint32_t kNoHit = 0xFFFFFFFFu;
  struct Hit {
    uint32_t prim = kNoHit;  // triangle index
    float u = 0, v = 0;      // barycentric weights of corners 1 and 2
    float t = 0;             // distance along the (unit) direction
    bool valid() const { return prim != kNoHit; }
  };
  struct Ray {
    Vec3f org, dir;
    float tfar;  // rays run over t in [0, tfar]
  };

  // The first hit along the ray, or an invalid Hit.
  Hit intersect(Vec3f org, Vec3f dir, float tfar) const;
  // n rays at once (one Embree stream call): hits[i] for rays[i]. (Embree's coherent-stream flag
  // traces a bake 27% faster but, measured on a sphere baked onto a sphere, misses hits that the
  // robust single-ray traversal finds: it stays off.)
  void intersect(const Ray* rays, Hit* hits, size_t n) const;
  // Whether anything lies on the ray.
  bool occluded(Vec3f org, Vec3f dir, float tfar) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace texforge
