// Local seam blending: Poisson editing (Perez et al. 2003) in the atlas, along seams, as Waechter
// et al. 2014 (TexRecon) apply it after global levelling. Each seam texel carries a correction
// `delta` (half the colour jump to the other view at its surface point), the correction falls to
// 0 at `width` texels from the seam inside the texel's patch (its face's view), and in between it
// is harmonic (4-neighbour Laplacian; texels of other patches and uncovered texels are not
// neighbours: Neumann). Corrections are added in linear light. One sparse SPD system over the
// strip texels, matrix-free preconditioned conjugate gradients, one channel at a time (about 40 bytes per
// strip texel).
#include <algorithm>
#include <array>
#include <cmath>

#include "photo/photo_impl.hpp"

namespace texforge::photo_impl {

size_t blend_seams(Image& tex, std::vector<uint16_t>& patch, std::vector<SeamTexel> seams, int width) {
  const int W = tex.width, H = tex.height;
  if (seams.empty() || width <= 0 || tex.channels != 3 || tex.type != PixelType::u8 || patch.size() != size_t(W) * H) return 0;
  constexpr uint16_t kMark = 0x8000, kLabel = 0x7fff;
  std::sort(seams.begin(), seams.end(), [](const SeamTexel& a, const SeamTexel& b) { return a.texel < b.texel; });
  seams.erase(std::unique(seams.begin(), seams.end(), [](const SeamTexel& a, const SeamTexel& b) { return a.texel == b.texel; }),
              seams.end());
  auto neighbours = [&](uint32_t t, auto&& visit) {
    const int x = int(t % uint32_t(W)), y = int(t / uint32_t(W));
    if (x > 0) visit(t - 1);
    if (x + 1 < W) visit(t + 1);
    if (y > 0) visit(t - uint32_t(W));
    if (y + 1 < H) visit(t + uint32_t(W));
  };
  // The strip: texels of the seam texels' patches within `width` steps, breadth first.
  std::vector<uint32_t> frontier, strip;
  frontier.reserve(seams.size());
  for (const SeamTexel& s : seams) patch[s.texel] |= kMark, frontier.push_back(s.texel);
  for (int d = 0; d < width && !frontier.empty(); ++d) {
    std::vector<uint32_t> next;
    for (uint32_t t : frontier)
      neighbours(t, [&](uint32_t n) {
        if (!(patch[n] & kMark) && patch[n] != 0 && patch[n] == (patch[t] & kLabel)) patch[n] |= kMark, next.push_back(n);
      });
    strip.insert(strip.end(), next.begin(), next.end());
    frontier = std::move(next);
  }
  std::sort(strip.begin(), strip.end());
  auto strip_index = [&](uint32_t t) -> long {
    const auto it = std::lower_bound(strip.begin(), strip.end(), t);
    return it != strip.end() && *it == t ? long(it - strip.begin()) : -1;
  };
  auto seam_index = [&](uint32_t t) -> long {
    const auto it = std::lower_bound(seams.begin(), seams.end(), t, [](const SeamTexel& s, uint32_t v) { return s.texel < v; });
    return it != seams.end() && it->texel == t ? long(it - seams.begin()) : -1;
  };
  // Laplacian over the strip, matrix-free: per unknown its same-patch neighbours that are
  // unknowns (index) and its diagonal (count of same-patch neighbours); seam texels are Dirichlet
  // (delta, into the right-hand side), same-patch texels beyond the strip Dirichlet 0.
  const size_t n = strip.size();
  std::vector<std::array<int32_t, 4>> nbr(n, {-1, -1, -1, -1});
  std::vector<uint8_t> diag(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t t = strip[i];
    const uint16_t label = patch[t] & kLabel;
    int k = 0;
    neighbours(t, [&](uint32_t m) {
      if ((patch[m] & kLabel) != label) return;
      ++diag[i];
      if (const long j = strip_index(m); j >= 0) nbr[i][size_t(k++)] = int32_t(j);
    });
  }
  // Apply a correction to one channel, in linear light.
  static const auto lut = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = srgb_to_linear(i / 255.f);
    return t;
  }();
  auto add = [&](uint32_t t, int c, float d) {
    uint8_t& v = tex.data[size_t(t) * 3 + size_t(c)];
    v = uint8_t(std::lround(255.f * linear_to_srgb(std::clamp(lut[v] + d, 0.f, 1.f))));
  };
  // Per channel (a third of the memory of solving all three at once): Jacobi-preconditioned
  // conjugate gradients.
  std::vector<float> x(n), r(n), p(n), q(n);
  for (int c = 0; c < 3; ++c) {
    auto channel = [c](const Vec3f& v) { return c == 0 ? v.x : (c == 1 ? v.y : v.z); };
    for (size_t i = 0; i < n; ++i) {
      float bi = 0;  // the seam texels next to it (looked up again per channel: no stored list)
      const uint16_t label = patch[strip[i]] & kLabel;
      neighbours(strip[i], [&](uint32_t m) {
        if ((patch[m] & kLabel) != label) return;
        if (const long js = seam_index(m); js >= 0) bi += channel(seams[size_t(js)].delta);
      });
      x[i] = 0, r[i] = bi, p[i] = bi / float(diag[i]);
    }
    auto rz_of = [&] {
      double s = 0;
      for (size_t i = 0; i < n; ++i) s += double(r[i]) * r[i] / diag[i];
      return s;
    };
    double rz = rz_of();
    const double rz0 = rz;
    for (int it = 0; it < 4 * width + 20 && rz > 1e-10 * rz0 && rz > 1e-20; ++it) {
      double pq = 0;
      for (size_t i = 0; i < n; ++i) {
        float s = p[i] * float(diag[i]);
        for (int32_t j : nbr[i])
          if (j >= 0) s -= p[size_t(j)];
        q[i] = s, pq += double(p[i]) * s;
      }
      if (!(pq > 0)) break;
      const float alpha = float(rz / pq);
      for (size_t i = 0; i < n; ++i) x[i] += alpha * p[i], r[i] -= alpha * q[i];
      const double rz_new = rz_of();
      const float beta = float(rz_new / rz);
      rz = rz_new;
      for (size_t i = 0; i < n; ++i) p[i] = r[i] / float(diag[i]) + beta * p[i];
    }
    for (const SeamTexel& s : seams) add(s.texel, c, channel(s.delta));
    for (size_t i = 0; i < n; ++i) add(strip[i], c, x[i]);
  }
  for (uint16_t& p : patch) p &= kLabel;
  return seams.size() + strip.size();
}

}  // namespace texforge::photo_impl
