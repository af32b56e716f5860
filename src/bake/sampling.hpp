// Bake internals: sample sequences for occlusion rays, local frames, texture lookups and vertex
// curvature. Small pure functions, tested directly (tests/unit/bake_test.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/image.hpp"
#include "core/math.hpp"
#include "core/mesh.hpp"

namespace texforge {

// Point i of an n-point Hammersley set in [0,1)^2, shifted modulo 1 by `rotation`
// (Cranley-Patterson rotation: every texel gets its own, so AO noise is not a pattern).
inline Vec2f hammersley(int i, int n, Vec2f rotation) {
  uint32_t b = uint32_t(i);
  b = (b << 16) | (b >> 16);
  b = ((b & 0x55555555u) << 1) | ((b & 0xAAAAAAAAu) >> 1);
  b = ((b & 0x33333333u) << 2) | ((b & 0xCCCCCCCCu) >> 2);
  b = ((b & 0x0F0F0F0Fu) << 4) | ((b & 0xF0F0F0F0u) >> 4);
  b = ((b & 0x00FF00FFu) << 8) | ((b & 0xFF00FF00u) >> 8);
  float u = (float(i) + 0.5f) / float(n) + rotation.x;
  float v = float(b) * 2.3283064365386963e-10f + rotation.y;
  u -= std::floor(u);
  v -= std::floor(v);
  return {u, v};
}

// A deterministic per-(seed, texel, sample) rotation in [0,1)^2 (integer hash, no global state).
inline Vec2f texel_rotation(uint32_t seed, uint32_t texel, uint32_t sample) {
  auto mix = [](uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
  };
  const uint32_t a = mix(seed * 0x9e3779b9u ^ mix(texel) ^ (sample * 0x85ebca6bu));
  const uint32_t b = mix(a + 0x632be5abu);
  return {float(a >> 8) * (1.f / 16777216.f), float(b >> 8) * (1.f / 16777216.f)};
}

// Cosine-weighted direction on the +Z hemisphere (Malley's method) from a point of [0,1)^2.
inline Vec3f cosine_direction(Vec2f s) {
  const float r = std::sqrt(s.x), phi = 6.28318530718f * s.y;
  return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.f, 1.f - s.x))};
}

// An orthonormal frame around unit n (Duff et al. 2017, branchless).
struct Frame {
  Vec3f t, b, n;
  Vec3f to_world(Vec3f v) const { return t * v.x + b * v.y + n * v.z; }
};
inline Frame make_frame(Vec3f n) {
  const float sign = std::copysign(1.f, n.z);
  const float a = -1.f / (sign + n.z);
  const float b = n.x * n.y * a;
  return {{1.f + sign * n.x * n.x * a, sign * b, -sign * n.x}, {b, sign + n.y * n.y * a, -n.y}, n};
}

// Bilinear lookup of an RGB(A) image at OBJ-style uv (v up, repeat wrap), in linear light:
// 8-bit sRGB texels go through `srgb_lut` (256 entries), 16-bit sRGB through srgb_to_linear,
// float texels are taken as linear. Grey images give grey.
Vec3f sample_bilinear_linear(const Image& image, float u, float v, const std::vector<float>& srgb_lut);

// Per-position mean curvature estimate (1/length, convex positive): the mean over incident edges
// (i, j) of dot(n_j - n_i, p_j - p_i) / |p_j - p_i|^2, with the mesh's per-corner normals read
// per position (mesh.normal with index == triangles, as compute_normals makes them).
std::vector<float> vertex_curvature(const Mesh& mesh);

// A robust magnitude for normalizing a signed field: the 95th percentile of |x| (1 when all are 0).
float robust_scale(const std::vector<float>& values);

}  // namespace texforge
