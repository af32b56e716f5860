// Bake map post-processing: gutter dilation, conversion to file pixel types, texture lookups and
// the curvature field used by the curvature map.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "bake/bake.hpp"
#include "bake/sampling.hpp"
#include "core/error.hpp"

namespace texforge {

Image encode_baked_map(const BakedMap& map, PixelType type) {
  const Image& src = map.image;
  const bool color = map.map == BakeMap::color;
  if (type == PixelType::f32) return src;
  const bool ranged = map.map == BakeMap::height || map.map == BakeMap::position || map.map == BakeMap::thickness;
  const float lo = map.value_min, span = map.value_max - map.value_min;
  Image out = make_image(src.width, src.height, src.channels, type, color ? ColorSpace::srgb : ColorSpace::linear);
  const size_t row = size_t(src.width) * src.channels;
  const float scale = type == PixelType::u8 ? 255.f : 65535.f;
  // Rows in parallel (a 2048^2 RGB map is 12.6M values: the whole-process time counts it).
  tbb::parallel_for(tbb::blocked_range<int>(0, src.height, 64), [&](const tbb::blocked_range<int>& ys) {
    for (size_t i = size_t(ys.begin()) * row, end = size_t(ys.end()) * row; i < end; ++i) {
      float x = src.row<float>(0)[i];
      if (ranged) x = span > 0.f ? (x - lo) / span : 0.5f;
      if (color) x = linear_to_srgb(std::clamp(x, 0.f, 1.f));
      const float q = std::round(std::clamp(x, 0.f, 1.f) * scale);
      if (type == PixelType::u8)
        out.data[i] = uint8_t(q);
      else
        reinterpret_cast<uint16_t*>(out.data.data())[i] = uint16_t(q);
    }
  });
  return out;
}

Vec3f sample_bilinear_linear(const Image& img, float u, float v, const std::vector<float>& lut) {
  const int W = img.width, H = img.height, ch = img.channels;
  if (!std::isfinite(u) || !std::isfinite(v) || img.empty()) return {0, 0, 0};
  const float fx = (u - std::floor(u)) * float(W) - 0.5f;
  const float fy = (1.f - (v - std::floor(v))) * float(H) - 0.5f;
  const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  const float ax = fx - float(x0), ay = fy - float(y0);
  auto wrap = [](int i, int n) { return ((i % n) + n) % n; };
  const bool srgb = img.color_space == ColorSpace::srgb;
  auto texel = [&](int x, int y) -> Vec3f {
    x = wrap(x, W), y = wrap(y, H);
    const size_t base = (size_t(y) * W + x) * ch;
    float c[3];
    const int rgb = ch >= 3 ? 3 : 1;
    for (int k = 0; k < rgb; ++k) {
      float value;
      if (img.type == PixelType::u8) {
        const uint8_t b = img.data[base + k];
        value = srgb ? lut[b] : b / 255.f;
      } else if (img.type == PixelType::u16) {
        const float s = reinterpret_cast<const uint16_t*>(img.data.data())[base + k] / 65535.f;
        value = srgb ? srgb_to_linear(s) : s;
      } else {
        value = reinterpret_cast<const float*>(img.data.data())[base + k];
      }
      c[k] = value;
    }
    if (rgb == 1) c[1] = c[2] = c[0];
    return {c[0], c[1], c[2]};
  };
  const Vec3f a = texel(x0, y0), b = texel(x0 + 1, y0), c = texel(x0, y0 + 1), d = texel(x0 + 1, y0 + 1);
  return (a * (1 - ax) + b * ax) * (1 - ay) + (c * (1 - ax) + d * ax) * ay;
}

std::vector<float> vertex_curvature(const Mesh& m) {
  std::vector<double> sum(m.positions.size(), 0.0);
  std::vector<uint32_t> count(m.positions.size(), 0);
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const Tri& t = m.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = t[k], j = t[(k + 1) % 3];
      const Vec3f e = m.positions[j] - m.positions[i];
      const float l2 = dot(e, e);
      if (!(l2 > 0.f)) continue;
      const Vec3f dn = m.normal.at(f, (k + 1) % 3) - m.normal.at(f, k);
      const double kappa = double(dot(dn, e)) / double(l2);
      sum[i] += kappa, sum[j] += kappa;
      ++count[i], ++count[j];
    }
  }
  std::vector<float> out(m.positions.size(), 0.f);
  for (size_t i = 0; i < out.size(); ++i)
    if (count[i]) out[i] = float(sum[i] / count[i]);
  return out;
}

float robust_scale(const std::vector<float>& values) {
  std::vector<float> a;
  a.reserve(values.size());
  for (float v : values)
    if (std::isfinite(v)) a.push_back(std::fabs(v));
  if (a.empty()) return 1.f;
  const size_t k = std::min(a.size() - 1, size_t(0.95 * double(a.size())));
  std::nth_element(a.begin(), a.begin() + k, a.end());
  return a[k] > 0.f ? a[k] : 1.f;
}

}  // namespace texforge
