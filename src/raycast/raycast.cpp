// Embree 3 behind RayCaster: one device and scene per caster, robust traversal (watertight at
// shared edges), geometry copied into Embree-allocated (SIMD-padded) buffers.
//
// Note: Embree's coherent stream mode (RTC_INTERSECT_CONTEXT_FLAG_COHERENT) missed ~0.2% of rays
// at shared edges of a closed sphere here, so streams are traced incoherent (robust).
#include "raycast/raycast.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace texforge {

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::string error;

  static void on_error(void* self, RTCError, const char* message) {
    auto* s = static_cast<Impl*>(self);
    if (s->error.empty()) s->error = message ? message : "unknown error";
  }
  void check() const {
    if (!error.empty()) throw Error("Embree: " + error);
  }
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

void set_ray(RTCRay& r, Vec3f org, Vec3f dir, float tfar) {
  r.org_x = org.x, r.org_y = org.y, r.org_z = org.z;
  r.dir_x = dir.x, r.dir_y = dir.y, r.dir_z = dir.z;
  r.tnear = 0.f;
  r.tfar = tfar;
  r.time = 0.f;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
}

void reset_hit(RTCHit& h) {
  h.geomID = RTC_INVALID_GEOMETRY_ID;
  h.primID = RTC_INVALID_GEOMETRY_ID;
  h.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

RayCaster::Hit hit_of(const RTCRayHit& rh) {
  RayCaster::Hit h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) h = {rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar};
  return h;
}

}  // namespace

RayCaster::RayCaster(const Mesh& mesh, Build build) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.device = rtcNewDevice("verbose=0");
  if (!m.device) throw Error("cannot create the Embree device");
  rtcSetDeviceErrorFunction(m.device, &Impl::on_error, &m);
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  const RTCBuildQuality quality = build == Build::fast ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM;
  rtcSetSceneBuildQuality(m.scene, quality);
  RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geom, quality);  // the scene's quality alone does not reach the triangles' BVH
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), mesh.positions.size()));
  auto* t = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(uint32_t), mesh.triangles.size()));
  if (!v || !t) {
    rtcReleaseGeometry(geom);
    m.check();
    throw Error("Embree could not allocate the mesh buffers");
  }
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    v[3 * i] = mesh.positions[i].x;
    v[3 * i + 1] = mesh.positions[i].y;
    v[3 * i + 2] = mesh.positions[i].z;
  }
  std::copy_n(reinterpret_cast<const uint32_t*>(mesh.triangles.data()), 3 * mesh.triangles.size(), t);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(m.scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(m.scene);
  m.check();
}

RayCaster::~RayCaster() = default;

RayCaster::Hit RayCaster::intersect(Vec3f org, Vec3f dir, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  set_ray(rh.ray, org, dir, tfar);
  reset_hit(rh.hit);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  return hit_of(rh);
}

void RayCaster::intersect(const Ray* rays, Hit* hits, size_t n) const {
  if (n == 0) return;
  thread_local std::vector<RTCRayHit> stream;
  if (stream.size() < n) stream.resize(n);
  for (size_t i = 0; i < n; ++i) {
    set_ray(stream[i].ray, rays[i].org, rays[i].dir, rays[i].tfar);
    reset_hit(stream[i].hit);
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  rtcIntersect1M(impl_->scene, &ctx, stream.data(), unsigned(n), sizeof(RTCRayHit));
  for (size_t i = 0; i < n; ++i) hits[i] = hit_of(stream[i]);
}

bool RayCaster::occluded(Vec3f org, Vec3f dir, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  set_ray(r, org, dir, tfar);
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar < 0.f;
}

}  // namespace texforge
