// Intrinsic decomposition: photo = albedo x shading (weather.hpp, section 1).
//
// Both methods work on the linear photo's intensity I = (r + g + b) / 3 and chroma rgb / I, and
// estimate the albedo intensity rho; then shading S = I / rho and albedo = rgb / S (= rho x chroma),
// so albedo x shading reproduces the photo exactly wherever clean_highlights did not step in.
//
// appgen  (Dong et al. 2011, as the paper's section 3.2.3 states it.) Chroma is clustered (a
//   deterministic k-means on the chromaticity (r, g) / (r + g + b), as many clusters as a tolerance
//   needs, at most kMaxClusters); stroked pixels are a material of their own (their cluster + K).
//   Local albedo: in a W x W window, the pixels of one cluster share one albedo intensity i_c.
//   Local shading: every cluster in the window has the window's mean shading, so
//   E0(window, c) = mean_{window, c}(I) / mean_window(I / rho), and F0 = sum over the windows holding
//   x of |rho(x) - E0|^2.
//   Solving F0 by its EM alternation alone (S = I / rho; rho(x) = the mean over the windows holding
//   x of E0) spreads information W/2 pixels per round: a region L pixels wide needs ~(L / W)^2
//   rounds. So the alternation starts from F0's linearisation, solved globally: at F0's fixed
//   point rho is constant along a cluster inside a window and, between neighbours p, q of clusters
//   a != b, the equal-mean-shading condition gives log rho(q) - log rho(p) =
//   log(mean_{window, b} I) - log(mean_{window, a} I) (averaged over the windows centred on p and q).
//   These log-albedo gradients (0 inside a cluster) are integrated by least squares (the Neumann
//   Poisson equation, solved exactly by a DCT), then `iterations` EM rounds (default 2) refine rho
//   with the exact E0 (the windows are all W x W windows, clipped at the image border; every
//   window sum is a box filter).
//   Coloured ambient (AppGen assumes white light): a cast shadow lit by a bluish sky has another
//   chroma than the sunlit part of the same material and would be clustered as a material of its
//   own, which puts the shadow into the albedo. shadow_untint finds such shadows (dark against the
//   window's lit pixels, and nearer their chroma once one global shadow tint, searched on a grid, is
//   divided out) and clusters them by their un-tinted colour, so the shadow goes to the shading;
//   their albedo takes the un-tinted chroma.
// retinex  Color Retinex (Grosse et al. 2009): a log-intensity gradient between neighbours is
//   reflectance where the unit-RGB chromaticity changes by more than kRetinexChroma or the
//   log-intensity gradient exceeds kRetinexGray, else shading (set to 0); the reflectance gradients
//   are integrated by least squares (the same Poisson solver). Stroke borders are reflectance.
//   Thresholds: the best mean LMSE over the six scenes of bench/weather (bench/results_weather_intrinsic.md).
// clean_highlights  deep shadows (I < 2% of the photo's 95th percentile: rho there is noise) and
//   highlights (a clipped photo channel, or rho over 1.25 x its 99.5th percentile) take the albedo of
//   their window's other pixels (a normalised box mean), or are clipped where none is near.
// Scale: rho is only known up to a factor; the result has the shading's 95th percentile at 1 (the
//   well-lit parts keep the photo's colour as albedo), lowered where the albedo's 99.9th percentile
//   channel would exceed 1.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

using Plane = std::vector<float>;

constexpr int kMaxClusters = 12;
constexpr float kChromaTolerance = 0.03f;   // chromaticity distance a cluster may span
constexpr int kDefaultIterations = 2;
constexpr float kRetinexChroma = 0.05f;     // unit-RGB chromaticity step that marks reflectance
constexpr float kRetinexGray = 2.0f;        // log-intensity step that marks reflectance
constexpr float kShadowFraction = 0.02f;    // deep shadow: I below this x the 95th percentile
constexpr float kShadowDark = 0.15f;        // shadow candidate: I below this x the local envelope

[[noreturn]] void fail(const std::string& what) { throw Error("decompose_intrinsic: " + what); }

template <typename F>
void parallel_rows(int h, int w, F&& f) {
  tbb::parallel_for(tbb::blocked_range<int>(0, h, std::max(1, 16384 / std::max(1, w))),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int y = r.begin(); y != r.end(); ++y) f(y);
                    });
}

struct Photo {
  int w = 0, h = 0;
  std::vector<float> rgb;  // linear, interleaved
  Plane intensity;         // (r + g + b) / 3
};

// The photo as linear RGB floats (grey replicated, alpha dropped), with its sanity checks.
Photo linear_photo(const Image& img) {
  if (img.empty()) fail("empty photo");
  if (img.channels < 1 || img.channels > 4) fail("photo has " + std::to_string(img.channels) + " channels");
  if (img.data.size() < img.row_bytes() * size_t(img.height)) fail("photo data is shorter than its size");
  Photo p;
  p.w = img.width, p.h = img.height;
  const size_t n = size_t(p.w) * p.h;
  p.rgb.resize(n * 3);
  p.intensity.resize(n);
  const bool srgb = img.color_space == ColorSpace::srgb;
  std::array<float, 256> lut8{};
  for (int k = 0; k < 256; ++k) lut8[k] = srgb ? srgb_to_linear(float(k) / 255.f) : float(k) / 255.f;
  const int colour = img.channels >= 3 ? 3 : 1;
  parallel_rows(p.h, p.w, [&](int y) {
    for (int x = 0; x < p.w; ++x) {
      float v[3] = {0, 0, 0};
      for (int c = 0; c < colour; ++c) {
        const size_t at = size_t(x) * img.channels + c;
        float f = 0;
        if (img.type == PixelType::u8) f = lut8[img.row<uint8_t>(y)[at]];
        else if (img.type == PixelType::u16) {
          f = float(img.row<uint16_t>(y)[at]) / 65535.f;
          if (srgb) f = srgb_to_linear(f);
        } else {
          f = img.row<float>(y)[at];
          if (srgb && std::isfinite(f)) f = srgb_to_linear(std::clamp(f, 0.f, 1.f));
        }
        v[c] = f;
      }
      if (colour == 1) v[1] = v[2] = v[0];
      const size_t i = size_t(y) * p.w + x;
      for (int c = 0; c < 3; ++c) p.rgb[i * 3 + c] = v[c];
      p.intensity[i] = (v[0] + v[1] + v[2]) / 3.f;
    }
  });
  float lo = INFINITY, hi = -INFINITY;
  for (float v : p.rgb) {
    if (!std::isfinite(v)) fail("photo has non-finite pixel values");
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (hi <= 1e-7f) fail("photo is black (nothing to separate)");
  if (lo < 0) fail("photo has negative pixel values");
  bool constant = true;
  for (size_t i = 3; i < p.rgb.size() && constant; ++i) constant = std::abs(p.rgb[i] - p.rgb[i % 3]) <= 1e-6f * hi;
  if (constant) fail("photo is constant (every pixel the same: nothing to separate)");
  return p;
}

std::vector<uint8_t> stroke_mask(const Image* strokes, int w, int h) {
  if (!strokes) return {};
  if (strokes->width != w || strokes->height != h)
    fail("stroke mask is " + std::to_string(strokes->width) + "x" + std::to_string(strokes->height) +
         ", the photo " + std::to_string(w) + "x" + std::to_string(h));
  if (strokes->channels != 1 || strokes->type != PixelType::u8) fail("stroke mask must be a 1-channel u8 image");
  if (strokes->data.size() < strokes->row_bytes() * size_t(h)) fail("stroke mask data is shorter than its size");
  std::vector<uint8_t> m(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m[size_t(y) * w + x] = strokes->row<uint8_t>(y)[x] != 0;
  return m;
}

// The q-quantile (q in [0, 1]) of a copy of v.
float quantile(Plane v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Every value of `v`, one per `stride`-th element (quantiles of big images on a sample).
Plane sampled(const Plane& v, size_t max_count = 1 << 18) {
  const size_t stride = std::max<size_t>(1, v.size() / max_count);
  Plane s;
  s.reserve(v.size() / stride + 1);
  for (size_t i = 0; i < v.size(); i += stride) s.push_back(v[i]);
  return s;
}

// W x W window sums (windows clipped at the border, outside = 0): the window of pixel q spans
// q - W/2 .. q + W/2 - 1 (integer division; centred for odd W). `mirrored` sums instead over the
// windows holding q: the centres q - W/2 + 1 .. q + W/2 (the same for odd W).
// Running sums in double along rows, then down strips of columns, both in parallel (O(1) per
// pixel at any W). `scratch` is reused (fresh multi-megabyte buffers cost more in page faults than
// the sums themselves).
void box_sum(const float* in, int w, int h, int window, bool mirrored, float* out, Plane& scratch) {
  const int a = mirrored ? window - 1 - window / 2 : window / 2;
  if (scratch.size() < size_t(w) * h) scratch.resize(size_t(w) * h);
  float* rows = scratch.data();
  // out[x] = sum of src[x - a .. x - a + W - 1] (inside the image)
  parallel_rows(h, w, [&](int y) {
    const float* src = in + size_t(y) * w;
    float* dst = rows + size_t(y) * w;
    double sum = 0;
    for (int k = 0; k < std::min(w, window - a); ++k) sum += src[k];
    for (int x = 0; x < w; ++x) {
      dst[x] = float(sum);
      if (x - a + window < w) sum += src[x - a + window];
      if (x - a >= 0) sum -= src[x - a];
    }
  });
  constexpr int kStrip = 64;
  tbb::parallel_for(tbb::blocked_range<int>(0, (w + kStrip - 1) / kStrip), [&](const tbb::blocked_range<int>& r) {
    double sum[kStrip];
    for (int s = r.begin(); s != r.end(); ++s) {
      const int x0 = s * kStrip, sw = std::min(kStrip, w - x0);
      std::fill(sum, sum + sw, 0.0);
      for (int k = 0; k < std::min(h, window - a); ++k)
        for (int x = 0; x < sw; ++x) sum[x] += rows[size_t(k) * w + x0 + x];
      for (int y = 0; y < h; ++y) {
        float* dst = out + size_t(y) * w + x0;
        for (int x = 0; x < sw; ++x) dst[x] = float(sum[x]);
        if (y - a + window < h) {
          const float* add = rows + size_t(y - a + window) * w + x0;
          for (int x = 0; x < sw; ++x) sum[x] += add[x];
        }
        if (y - a >= 0) {
          const float* sub = rows + size_t(y - a) * w + x0;
          for (int x = 0; x < sw; ++x) sum[x] -= sub[x];
        }
      }
    }
  });
}

Plane box_sum(const Plane& in, int w, int h, int window, bool mirrored = false) {
  Plane out(in.size()), scratch;
  box_sum(in.data(), w, h, window, mirrored, out.data(), scratch);
  return out;
}

// Reused buffers of the per-cluster passes.
struct Work {
  Plane in, mask, sum, count, e0, e0_sum, scratch;
  void size(size_t n) {
    for (Plane* p : {&in, &mask, &sum, &count, &e0, &e0_sum})
      if (p->size() < n) p->resize(n);
  }
};

template <typename F>
void parallel_n(size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) f(i);
  });
}

// Least-squares integration of a gradient field with Neumann borders: u minimising
// sum (u(x+1, y) - u(x, y) - gx)^2 + (u(x, y+1) - u(x, y) - gy)^2 (gx in the last column and gy
// in the last row unused), zero mean. The normal equations are the 5-point Poisson equation, which
// the DCT-II diagonalises (cv::dct needs even sizes: an odd side gets one more column / row joined
// by zero gradients, which leaves the rest of the solution unchanged).
Plane integrate_gradients(const Plane& gx, const Plane& gy, int w, int h) {
  const int W = w + (w & 1), H = h + (h & 1);
  cv::Mat f(H, W, CV_64F, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    double* row = f.ptr<double>(y);
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      double d = 0;
      if (x + 1 < w) d += gx[i];
      if (x > 0) d -= gx[i - 1];
      if (y + 1 < h) d += gy[i];
      if (y > 0) d -= gy[i - w];
      row[x] = d;
    }
  }
  cv::Mat F;
  cv::dct(f, F);
  std::vector<double> cx(W), cy(H);
  for (int k = 0; k < W; ++k) cx[k] = 2.0 * std::cos(std::numbers::pi * k / W) - 2.0;
  for (int l = 0; l < H; ++l) cy[l] = 2.0 * std::cos(std::numbers::pi * l / H) - 2.0;
  for (int l = 0; l < H; ++l) {
    double* row = F.ptr<double>(l);
    for (int k = 0; k < W; ++k) row[k] = (k == 0 && l == 0) ? 0.0 : row[k] / (cx[k] + cy[l]);
  }
  cv::Mat u;
  cv::dct(F, u, cv::DCT_INVERSE);
  Plane out(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) out[size_t(y) * w + x] = float(u.at<double>(y, x));
  return out;
}

// ---- chroma clusters --------------------------------------------------------------------------

struct Labels {
  int count = 0;               // labels 0 .. count - 1
  std::vector<uint8_t> id;     // per pixel
};

std::array<float, 2> chromaticity(const float* rgb, float eps) {
  const float s = rgb[0] + rgb[1] + rgb[2] + 3 * eps;
  return {(rgb[0] + eps) / s, (rgb[1] + eps) / s};
}

float dist2(const std::array<float, 2>& a, const std::array<float, 2>& b) {
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
}

// Deterministic k-means on chromaticities: farthest-point seeding while a sample lies farther than
// kChromaTolerance from every centre (at most kMaxClusters), Lloyd rounds, clusters under 0.3% of
// the sample dropped.
std::vector<std::array<float, 2>> kmeans_centres(const std::vector<std::array<float, 2>>& s) {
  std::vector<std::array<float, 2>> centre;
  {
    std::array<float, 2> m{0, 0};
    for (const auto& c : s) m[0] += c[0], m[1] += c[1];
    centre.push_back({m[0] / float(s.size()), m[1] / float(s.size())});
  }
  std::vector<float> d(s.size());
  std::vector<int> owner(s.size());
  auto assign = [&] {
    for (size_t i = 0; i < s.size(); ++i) {
      float best = INFINITY;
      for (size_t k = 0; k < centre.size(); ++k)
        if (const float e = dist2(s[i], centre[k]); e < best) best = e, owner[i] = int(k);
      d[i] = best;
    }
  };
  auto lloyd = [&](int rounds) {
    for (int r = 0; r < rounds; ++r) {
      assign();
      std::vector<std::array<double, 3>> acc(centre.size(), {0, 0, 0});
      for (size_t i = 0; i < s.size(); ++i) acc[owner[i]][0] += s[i][0], acc[owner[i]][1] += s[i][1], acc[owner[i]][2] += 1;
      for (size_t k = 0; k < centre.size(); ++k)
        if (acc[k][2] > 0) centre[k] = {float(acc[k][0] / acc[k][2]), float(acc[k][1] / acc[k][2])};
    }
    assign();
  };
  const float tol2 = kChromaTolerance * kChromaTolerance;
  while (int(centre.size()) < kMaxClusters) {
    lloyd(3);
    size_t far = 0;
    for (size_t i = 1; i < s.size(); ++i)
      if (d[i] > d[far]) far = i;
    if (d[far] <= tol2) break;
    centre.push_back(s[far]);
  }
  lloyd(10);
  std::vector<size_t> members(centre.size(), 0);
  for (int o : owner) ++members[o];
  std::vector<std::array<float, 2>> kept;
  for (size_t k = 0; k < centre.size(); ++k)
    if (double(members[k]) >= 0.003 * double(s.size())) kept.push_back(centre[k]);
  if (!kept.empty() && kept.size() < centre.size()) {
    centre = kept;
    lloyd(3);
  }
  return centre;
}

// Shadow candidates: darker than kShadowDark x the upper envelope of I (the max over 2W + 1 of a
// 3x3 mean), not black, with a lit reference: the mean colour of the window's lit pixels (I at
// least half the envelope). Returns the candidates' pixel indices and references.
struct Candidates {
  std::vector<size_t> index;
  std::vector<std::array<float, 3>> reference;
};

Candidates shadow_candidates(const Photo& p, int window, float bright) {
  const int w = p.w, h = p.h;
  const size_t n = size_t(w) * h;
  cv::Mat I(h, w, CV_32F, const_cast<float*>(p.intensity.data())), blurred, envelope;
  cv::blur(I, blurred, cv::Size(3, 3));
  cv::dilate(blurred, envelope, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * window + 1, 2 * window + 1)));
  const float* env = envelope.ptr<float>(0);
  Plane mask(n), ch[3] = {Plane(n), Plane(n), Plane(n)};
  for (size_t i = 0; i < n; ++i) {
    const bool lit = p.intensity[i] >= 0.5f * env[i];
    mask[i] = lit ? 1.f : 0.f;
    for (int k = 0; k < 3; ++k) ch[k][i] = lit ? p.rgb[i * 3 + k] : 0.f;
  }
  const Plane count = box_sum(mask, w, h, window);
  Plane ref[3];
  for (int k = 0; k < 3; ++k) ref[k] = box_sum(ch[k], w, h, window);
  Candidates c;
  for (size_t i = 0; i < n; ++i)
    if (count[i] >= 1.f && p.intensity[i] < kShadowDark * env[i] && p.intensity[i] > 0.002f * bright) {
      c.index.push_back(i);
      c.reference.push_back({ref[0][i] / count[i], ref[1][i] / count[i], ref[2][i] / count[i]});
    }
  return c;
}

// Cast shadows lit by a coloured sky only have another chroma than the sunlit part of the same
// material: chroma(albedo x sky) instead of chroma(albedo x sun). One global shadow tint explains
// all of them: the un-tinting multipliers m (searched on a grid of chromaticity ratios, log r/g and
// log b/g in [-1.5, 1.5] in steps of 0.1) that best map the candidates' colours x m onto their lit
// references' chromaticity (sum of squared distances capped at 2 kChromaTolerance); m counts only
// if it halves that cost against m = 1. A candidate is then a shadow when x m brings it nearer its
// reference. Returns per pixel the multipliers ([3] = 1 on shadows), or nothing without a tint.
std::vector<std::array<float, 4>> shadow_untint(const Photo& p, const Candidates& cand, float bright) {
  const size_t n = size_t(p.w) * p.h;
  const float eps = 1e-4f * bright;
  if (cand.index.size() < std::max<size_t>(50, n / 1000)) return {};
  std::vector<std::array<float, 2>> ref(cand.index.size());
  for (size_t j = 0; j < ref.size(); ++j) ref[j] = chromaticity(cand.reference[j].data(), eps);
  const size_t stride = std::max<size_t>(1, cand.index.size() / 4000);
  const float cap2 = 4 * kChromaTolerance * kChromaTolerance;
  auto cost = [&](const std::array<float, 3>& m) {
    double c = 0;
    for (size_t j = 0; j < cand.index.size(); j += stride) {
      const float* v = &p.rgb[cand.index[j] * 3];
      const float u[3] = {v[0] * m[0], v[1] * m[1], v[2] * m[2]};
      c += std::min(cap2, dist2(chromaticity(u, eps), ref[j]));
    }
    return c;
  };
  const double none = cost({1.f, 1.f, 1.f});
  double best = none;
  std::array<float, 3> m_best{1.f, 1.f, 1.f};
  for (int a = -15; a <= 15; ++a)
    for (int b = -15; b <= 15; ++b) {
      const std::array<float, 3> m{std::exp(0.1f * a), 1.f, std::exp(0.1f * b)};
      if (const double c = cost(m); c < best) best = c, m_best = m;
    }
  if (best > 0.5 * none) return {};
  std::vector<std::array<float, 4>> out(n, {1.f, 1.f, 1.f, 0.f});
  const float norm = 3.f / (m_best[0] + m_best[1] + m_best[2]);
  for (size_t j = 0; j < cand.index.size(); ++j) {
    const size_t i = cand.index[j];
    const float* v = &p.rgb[i * 3];
    const float u[3] = {v[0] * m_best[0], v[1] * m_best[1], v[2] * m_best[2]};
    if (dist2(chromaticity(u, eps), ref[j]) < dist2(chromaticity(v, eps), ref[j]))
      out[i] = {m_best[0] * norm, m_best[1] * norm, m_best[2] * norm, 1.f};
  }
  return out;
}

// Chroma clusters (labels): k-means on a sample of the pixels that are neither deep shadow nor a
// shadow found by shadow_untint; shadows are labelled by their un-tinted colour. Every pixel takes
// its nearest centre; stroked pixels get their cluster + K.
Labels chroma_labels(const Photo& p, const std::vector<uint8_t>& strokes, float bright, int window,
                     std::vector<std::array<float, 4>>& untint) {
  const size_t n = size_t(p.w) * p.h;
  const float eps = 1e-4f * bright;
  const size_t stride = std::max<size_t>(1, n / 40000);
  const Candidates cand = shadow_candidates(p, window, bright);
  std::vector<uint8_t> is_cand(n, 0);
  for (size_t i : cand.index) is_cand[i] = 1;
  auto sample = [&](auto&& keep) {
    std::vector<std::array<float, 2>> s;
    for (size_t i = 0; i < n; i += stride)
      if (p.intensity[i] >= kShadowFraction * bright && keep(i)) s.push_back(chromaticity(&p.rgb[i * 3], eps));
    if (s.empty())
      for (size_t i = 0; i < n; i += stride) s.push_back(chromaticity(&p.rgb[i * 3], eps));
    return s;
  };
  untint = shadow_untint(p, cand, bright);
  auto is_shadow = [&](size_t i) { return !untint.empty() && untint[i][3] == 1.f; };
  const std::vector<std::array<float, 2>> centre = kmeans_centres(sample([&](size_t i) { return !is_shadow(i); }));
  Labels L;
  const int K = int(centre.size());
  L.count = strokes.empty() ? K : 2 * K;
  L.id.resize(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      float u[3];
      for (int k = 0; k < 3; ++k) u[k] = p.rgb[i * 3 + k] * (is_shadow(i) ? untint[i][k] : 1.f);
      const auto c = chromaticity(u, eps);
      int best = 0;
      float bd = INFINITY;
      for (int k = 0; k < K; ++k)
        if (const float e = dist2(c, centre[k]); e < bd) bd = e, best = k;
      L.id[i] = uint8_t(best + (!strokes.empty() && strokes[i] ? K : 0));
    }
  });
  return L;
}

// ---- appgen ---------------------------------------------------------------------------------

// A cluster's pixels' bounding box grown by W (clipped): every window sum that involves the cluster
// lies inside, so its box filters run on that crop only.
struct Roi {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // half-open
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

std::vector<Roi> cluster_rois(const Labels& L, int w, int h, int margin) {
  std::vector<Roi> r(L.count, Roi{w, h, 0, 0});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      Roi& b = r[L.id[size_t(y) * w + x]];
      b.x0 = std::min(b.x0, x), b.y0 = std::min(b.y0, y), b.x1 = std::max(b.x1, x + 1), b.y1 = std::max(b.y1, y + 1);
    }
  for (Roi& b : r)
    if (!b.empty())
      b = {std::max(0, b.x0 - margin), std::max(0, b.y0 - margin), std::min(w, b.x1 + margin), std::min(h, b.y1 + margin)};
  return r;
}

// Per cluster c on its crop: the window sums of I over c's pixels and the count of c's pixels
// (into work.sum, work.count, crop-sized).
void cluster_sums(const Photo& p, const Labels& L, int c, const Roi& b, int window, Work& work) {
  const int rw = b.width(), rh = b.height();
  work.size(size_t(rw) * rh);
  parallel_rows(rh, rw, [&](int y) {
    for (int x = 0; x < rw; ++x) {
      const size_t i = size_t(y + b.y0) * p.w + (x + b.x0), j = size_t(y) * rw + x;
      const bool m = L.id[i] == c;
      work.mask[j] = m ? 1.f : 0.f;
      work.in[j] = m ? p.intensity[i] : 0.f;
    }
  });
  box_sum(work.in.data(), rw, rh, window, false, work.sum.data(), work.scratch);
  box_sum(work.mask.data(), rw, rh, window, false, work.count.data(), work.scratch);
}

// log rho from F0's linearisation: between neighbours of different clusters a (at p) and b (at q),
// log rho(q) - log rho(p) = the windows' log(mean_b I) - log(mean_a I); 0 between neighbours of one
// cluster. One pass per cluster: its window means (two box sums), added into the gradients of the
// edges it borders.
Plane appgen_log_albedo(const Photo& p, const Labels& L, int window) {
  const int w = p.w, h = p.h;
  const size_t n = size_t(w) * h;
  Plane gx(n, 0.f), gy(n, 0.f);
  const std::vector<Roi> rois = cluster_rois(L, w, h, window);
  Work work;
  for (int c = 0; c < L.count; ++c) {
    const Roi& b = rois[c];
    if (b.empty()) continue;
    cluster_sums(p, L, c, b, window, work);
    const Work& cs = work;
    const int rw = b.width();
    auto log_mean = [&](int x, int y) {  // image coordinates inside the crop
      const size_t j = size_t(y - b.y0) * rw + (x - b.x0);
      return std::log(std::max(cs.sum[j], 1e-12f * cs.count[j] + 1e-30f) / std::max(cs.count[j], 1e-6f));
    };
    parallel_rows(b.height(), rw, [&](int yy) {
      const int y = yy + b.y0;
      for (int x = b.x0; x < b.x1; ++x) {
        const size_t i = size_t(y) * w + x;
        const int a = L.id[i];
        if (x + 1 < b.x1 && L.id[i + 1] != a && (a == c || L.id[i + 1] == c)) {
          const float v = 0.5f * (log_mean(x, y) + log_mean(x + 1, y));
          gx[i] += L.id[i + 1] == c ? v : -v;
        }
        if (y + 1 < b.y1 && L.id[i + w] != a && (a == c || L.id[i + w] == c)) {
          const float v = 0.5f * (log_mean(x, y) + log_mean(x, y + 1));
          gy[i] += L.id[i + w] == c ? v : -v;
        }
      }
    });
  }
  return integrate_gradients(gx, gy, w, h);
}

// EM rounds on F0: S = I / rho, M = the windows' mean S, E0(window, c) = mean_{window, c} I / M,
// rho(x) = the mean of E0(window, c(x)) over the windows holding x (every window holding x holds a
// pixel of c(x): x itself).
void appgen_em(const Photo& p, const Labels& L, int window, int rounds, Plane& rho) {
  const int w = p.w, h = p.h;
  const size_t n = size_t(w) * h;
  const std::vector<Roi> rois = cluster_rois(L, w, h, window);
  Work work;
  Plane shading(n), next(n, 0.f);
  const Plane ones(n, 1.f);
  const Plane window_pixels = box_sum(ones, w, h, window);
  // the number of windows holding x; each holds x, so c(x) is present in all of them
  const Plane holding = box_sum(ones, w, h, window, true);
  for (int r = 0; r < rounds; ++r) {
    parallel_n(n, [&](size_t i) { shading[i] = p.intensity[i] / rho[i]; });
    Plane mean_shading = box_sum(shading, w, h, window);
    parallel_n(n, [&](size_t i) { mean_shading[i] = std::max(mean_shading[i] / window_pixels[i], 1e-20f); });
    for (int c = 0; c < L.count; ++c) {
      const Roi& b = rois[c];
      if (b.empty()) continue;
      cluster_sums(p, L, c, b, window, work);
      const Work& cs = work;
      const int rw = b.width(), rh = b.height();
      float* e0 = work.e0.data();
      parallel_rows(rh, rw, [&](int y) {
        for (int x = 0; x < rw; ++x) {
          const size_t j = size_t(y) * rw + x, i = size_t(y + b.y0) * w + (x + b.x0);
          e0[j] = cs.count[j] > 0.5f ? cs.sum[j] / cs.count[j] / mean_shading[i] : 0.f;
        }
      });
      box_sum(e0, rw, rh, window, true, work.e0_sum.data(), work.scratch);
      const float* e0_sum = work.e0_sum.data();
      parallel_rows(rh, rw, [&](int y) {
        for (int x = 0; x < rw; ++x) {
          const size_t j = size_t(y) * rw + x, i = size_t(y + b.y0) * w + (x + b.x0);
          if (L.id[i] == c) next[i] = std::max(e0_sum[j] / std::max(holding[i], 1.f), 1e-20f);
        }
      });
    }
    rho.swap(next);
  }
}

// ---- retinex --------------------------------------------------------------------------------

Plane retinex_log_albedo(const Photo& p, const std::vector<uint8_t>& strokes, float bright) {
  const int w = p.w, h = p.h;
  const size_t n = size_t(w) * h;
  const float eps = 1e-4f * bright;
  Plane log_i(n), unit(n * 3);
  for (size_t i = 0; i < n; ++i) {
    log_i[i] = std::log(p.intensity[i] + eps);
    const float* c = &p.rgb[i * 3];
    const float norm = std::sqrt((c[0] + eps) * (c[0] + eps) + (c[1] + eps) * (c[1] + eps) + (c[2] + eps) * (c[2] + eps));
    for (int k = 0; k < 3; ++k) unit[i * 3 + k] = (c[k] + eps) / norm;
  }
  Plane gx(n, 0.f), gy(n, 0.f);
  auto reflectance = [&](size_t a, size_t b) {
    const float dl = log_i[b] - log_i[a];
    float dc = 0;
    for (int k = 0; k < 3; ++k) dc += (unit[b * 3 + k] - unit[a * 3 + k]) * (unit[b * 3 + k] - unit[a * 3 + k]);
    const bool stroke_edge = !strokes.empty() && strokes[a] != strokes[b];
    return (std::sqrt(dc) > kRetinexChroma || std::abs(dl) > kRetinexGray || stroke_edge) ? dl : 0.f;
  };
  parallel_rows(h, w, [&](int y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (x + 1 < w) gx[i] = reflectance(i, i + 1);
      if (y + 1 < h) gy[i] = reflectance(i, i + w);
    }
  });
  return integrate_gradients(gx, gy, w, h);
}

// ---- common ---------------------------------------------------------------------------------

// Pixels flagged in `bad` take the normalised box mean of rho over the window's other pixels
// (up to 4 passes for wide regions); pixels with none near are left unchanged.
void fill_from_neighbours(Plane& rho, const std::vector<uint8_t>& bad, int w, int h, int window) {
  const size_t n = rho.size();
  std::vector<uint8_t> todo = bad;
  for (int pass = 0; pass < 4; ++pass) {
    Plane v(n), m(n);
    size_t left = 0;
    for (size_t i = 0; i < n; ++i) {
      m[i] = todo[i] ? 0.f : 1.f;
      v[i] = todo[i] ? 0.f : rho[i];
      left += todo[i];
    }
    if (left == 0) return;
    const Plane vs = box_sum(v, w, h, window), ms = box_sum(m, w, h, window);
    for (size_t i = 0; i < n; ++i)
      if (todo[i] && ms[i] >= 1.f) rho[i] = vs[i] / ms[i], todo[i] = 0;
  }
}

void clean(const Photo& p, Plane& rho, float bright, int window) {
  const size_t n = rho.size();
  const float hi = 1.25f * quantile(sampled(rho), 0.995);
  float photo_max = 0;
  for (float v : p.rgb) photo_max = std::max(photo_max, v);
  std::vector<uint8_t> bad(n, 0);
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    const float* c = &p.rgb[i * 3];
    const bool clipped = photo_max > 0.5f && std::max({c[0], c[1], c[2]}) >= 0.995f * photo_max && photo_max >= 0.99f;
    bad[i] = p.intensity[i] < kShadowFraction * bright || clipped || rho[i] > hi;
    count += bad[i];
  }
  if (count == 0 || count == n) return;
  fill_from_neighbours(rho, bad, p.w, p.h, window);
  for (size_t i = 0; i < n; ++i) rho[i] = std::min(rho[i], hi);
}

IntrinsicResult assemble(const Photo& p, const std::vector<std::array<float, 4>>& untint, const Plane& cleaned_rho) {
  const size_t n = size_t(p.w) * p.h;
  Plane shading(n);
  for (size_t i = 0; i < n; ++i) shading[i] = p.intensity[i] / std::max(cleaned_rho[i], 1e-20f);
  // albedo = rgb / S on the untouched pixels (exact reproduction); cleaned pixels keep the photo's
  // chroma at the new intensity.
  std::vector<float> albedo(n * 3);
  const float tiny = 1e-7f;
  for (size_t i = 0; i < n; ++i) {
    const float I = p.intensity[i];
    for (int k = 0; k < 3; ++k)
      albedo[i * 3 + k] = I > tiny ? p.rgb[i * 3 + k] * (cleaned_rho[i] / I) : cleaned_rho[i];
    if (!untint.empty() && untint[i][0] != 1.f && I > tiny) {  // a shadow: its chroma without the tint
      float c[3], sum = 0;
      for (int k = 0; k < 3; ++k) c[k] = p.rgb[i * 3 + k] * untint[i][k], sum += c[k];
      for (int k = 0; k < 3; ++k) albedo[i * 3 + k] = cleaned_rho[i] * 3.f * c[k] / std::max(sum, 1e-20f);
    }
  }
  // global scale: shading's 95th percentile -> 1, unless the albedo's 99.9th percentile channel
  // would exceed 1
  double scale = 1.0 / std::max(1e-20f, quantile(sampled(shading), 0.95));
  {
    Plane amax(n);
    for (size_t i = 0; i < n; ++i) amax[i] = std::max({albedo[i * 3], albedo[i * 3 + 1], albedo[i * 3 + 2]});
    const double a999 = quantile(sampled(amax), 0.999);
    if (a999 / scale > 1.0) scale = a999;
  }
  IntrinsicResult r;
  r.albedo = make_image(p.w, p.h, 3, PixelType::f32, ColorSpace::linear);
  r.shading = make_image(p.w, p.h, 1, PixelType::f32, ColorSpace::linear);
  float* a = reinterpret_cast<float*>(r.albedo.data.data());
  float* s = reinterpret_cast<float*>(r.shading.data.data());
  for (size_t i = 0; i < n; ++i) {
    s[i] = float(shading[i] * scale);
    for (int k = 0; k < 3; ++k) a[i * 3 + k] = float(albedo[i * 3 + k] / scale);
  }
  return r;
}

}  // namespace

IntrinsicResult decompose_intrinsic(const Image& photo, const IntrinsicOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.window < 2) fail("window must be at least 2 pixels (got " + std::to_string(options.window) + ")");
  if (options.iterations < 0) fail("iterations must not be negative (got " + std::to_string(options.iterations) + ")");
  const Photo p = linear_photo(photo);
  const std::vector<uint8_t> strokes = stroke_mask(options.strokes, p.w, p.h);
  const float bright = std::max(1e-12f, quantile(sampled(p.intensity), 0.95));
  const int window = std::min(options.window, std::max(p.w, p.h));
  Plane rho;
  std::vector<std::array<float, 4>> untint;
  if (options.method == IntrinsicMethod::appgen) {
    const Labels labels = chroma_labels(p, strokes, bright, window, untint);
    rho = appgen_log_albedo(p, labels, window);
    for (float& v : rho) v = std::exp(v);
    appgen_em(p, labels, window, options.iterations > 0 ? options.iterations : kDefaultIterations, rho);
  } else {
    rho = retinex_log_albedo(p, strokes, bright);
    for (float& v : rho) v = std::exp(v);
  }
  Plane cleaned = rho;
  if (options.clean_highlights) clean(p, cleaned, bright, window);
  IntrinsicResult r = assemble(p, untint, cleaned);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace texforge
