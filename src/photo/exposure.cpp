// Exposure normalization: one affine colour map per photo and channel, s' = gain * s + bias on
// sRGB-encoded values in [0, 1] (how cameras and photo pipelines shift exposure, white balance
// and black level), fitted so every photo agrees with the consensus of all photos: per face the
// per-channel median of its candidates' (corrected) colours. Robust (Huber-weighted) least
// squares per photo and channel, pulled towards the identity by a prior worth kPrior faces, so a
// photo that sees little keeps its colours (and a stronger prior on the bias, the rarer change);
// three rounds of consensus and fit; the average correction is fixed to the identity. Global
// seam levelling then only has to remove what is left at the seams.
#include <algorithm>
#include <cmath>

#include "photo/photo_impl.hpp"

namespace texforge::photo_impl {

namespace {

float channel(const Vec3f& v, int c) { return c == 0 ? v.x : (c == 1 ? v.y : v.z); }

}  // namespace

std::vector<ColorCorrection> estimate_exposure(const Candidates& c, size_t views) {
  const size_t F = c.start.size() - 1;
  std::vector<ColorCorrection> corr(views);
  // Candidate colours in sRGB encoding (face means in linear light, re-encoded).
  std::vector<Vec3f> s(c.list.size());
  for (size_t i = 0; i < s.size(); ++i) {
    const Vec3f& l = c.list[i].color;
    s[i] = {linear_to_srgb(std::clamp(l.x, 0.f, 1.f)), linear_to_srgb(std::clamp(l.y, 0.f, 1.f)),
            linear_to_srgb(std::clamp(l.z, 0.f, 1.f))};
  }
  constexpr double kPrior = 20.0;   // faces' worth of pull towards gain 1, bias 0
  constexpr double kBiasPrior = 200.0;
  constexpr float kHuber = 0.05f;   // residuals beyond this (sRGB units) are down-weighted
  std::vector<float> consensus(F * 3, -1.f), tmp;
  for (int round = 0; round < 3; ++round) {
    // Consensus per face and channel: the median of the corrected colours (>= 2 views).
    for (size_t f = 0; f < F; ++f) {
      const uint32_t b = c.start[f], e = c.start[f + 1];
      if (e - b < 2) continue;
      for (int ch = 0; ch < 3; ++ch) {
        tmp.clear();
        for (uint32_t i = b; i < e; ++i) tmp.push_back(corr[c.list[i].view].apply(channel(s[i], ch), ch));
        std::nth_element(tmp.begin(), tmp.begin() + long(tmp.size() / 2), tmp.end());
        float med = tmp[tmp.size() / 2];
        if (tmp.size() % 2 == 0) med = 0.5f * (med + *std::max_element(tmp.begin(), tmp.begin() + long(tmp.size() / 2)));
        consensus[3 * f + size_t(ch)] = med;
      }
    }
    // Per view and channel: weighted least squares of consensus ~ gain * s + bias, with the prior.
    for (size_t v = 0; v < views; ++v)
      for (int ch = 0; ch < 3; ++ch) {
        float gain = corr[v].gain[size_t(ch)], bias = corr[v].bias[size_t(ch)];
        for (int irls = 0; irls < 5; ++irls) {
          // Normal equations of sum w (g x + b - y)^2, the prior being kPrior pseudo-faces on the
          // identity (half at x = y = 0.25, half at 0.75).
          double sxx = kPrior * (0.25 * 0.25 + 0.75 * 0.75) / 2, sx = kPrior * 0.5, s1 = kPrior, sxy = sxx, sy = sx;
          s1 += kBiasPrior;  // and a bias of 0 weighs more: a black-level shift is rarer than a gain
          for (size_t f = 0; f < F; ++f) {
            const float y = consensus[3 * f + size_t(ch)];
            if (y < 0) continue;
            for (uint32_t i = c.start[f]; i < c.start[f + 1]; ++i) {
              if (c.list[i].view != v) continue;
              const float x = channel(s[i], ch);
              const float r = std::fabs(gain * x + bias - y);
              const double w = r <= kHuber ? 1.0 : kHuber / r;
              sxx += w * x * x, sx += w * x, s1 += w, sxy += w * x * y, sy += w * y;
            }
          }
          const double det = sxx * s1 - sx * sx;
          if (!(det > 1e-12)) break;
          gain = float((sxy * s1 - sx * sy) / det);
          bias = float((sxx * sy - sx * sxy) / det);
        }
        // Plausible exposure changes only.
        corr[v].gain[size_t(ch)] = std::clamp(gain, 0.5f, 2.f);
        corr[v].bias[size_t(ch)] = std::clamp(bias, -0.2f, 0.2f);
      }
    // Gauge: the average correction is the identity (the texture keeps the photos' average
    // exposure; only their differences are removed).
    for (int ch = 0; ch < 3; ++ch) {
      double g = 0, b = 0;
      for (const ColorCorrection& k : corr) g += k.gain[size_t(ch)], b += k.bias[size_t(ch)];
      g /= double(views), b /= double(views);
      for (ColorCorrection& k : corr) {
        k.gain[size_t(ch)] = float(k.gain[size_t(ch)] / g);
        k.bias[size_t(ch)] = float((k.bias[size_t(ch)] - b) / g);
      }
    }
  }
  return corr;
}

void apply_exposure(Candidates& c, const std::vector<ColorCorrection>& corr) {
  for (Candidate& k : c.list) {
    const ColorCorrection& m = corr[k.view];
    float* l[3] = {&k.color.x, &k.color.y, &k.color.z};
    for (int ch = 0; ch < 3; ++ch)
      *l[ch] = srgb_to_linear(std::clamp(m.apply(linear_to_srgb(std::clamp(*l[ch], 0.f, 1.f)), ch), 0.f, 1.f));
  }
}

}  // namespace texforge::photo_impl
