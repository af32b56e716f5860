// weather/shading: shape from shading, a grey shading image -> height + tangent-space normal map.
//
// Frames. Image space as weather.hpp: x right (column c), y up (towards row 0), z towards the
// viewer. The height h(c, r) is in pixel units; its slopes are gx = dh/dc and gr = dh/dr (rows run
// down), so the surface normal is n ~ (-gx, +gr, 1) in image space, and a Lambertian shading is
// E = rho * max(0, n . L).
//
// Shading normalization (both methods). The shading's scale rho (albedo x light power) is not
// known: rho = mean(E) / (L.z * c), where c = mean(n.z) of the surface, taken from the recovered
// surface itself (multiscale refines it once per outer pass; Tsai-Shah uses c = 1, flat ground).
//
// tsai_shah (the paper's baseline, Tsai & Shah 1994): the reflectance map of eq. 4.1,
// R(p, q) = (1 + p ps + q qs) / (sqrt(1 + p^2 + q^2) sqrt(1 + ps^2 + qs^2)), with the paper's backward
// differences p = Z(x,y) - Z(x-1,y), q = Z(x,y) - Z(x,y-1) (x the column, y the row, so ps = -Lx/Lz,
// qs = +Ly/Lz), f(Z) = E - R linearized in Z(x,y) to first order, and a Newton step per pixel,
// Z <- Z - f / f'(Z), where the neighbours Z(x-1,y), Z(x,y-1) are those of the previous sweep (Jacobi),
// for a fixed number of sweeps from Z = 0. The step is damped where f' is tiny
// (f f' / (f'^2 + 1e-4), as the original's Kalman-style gain does).
//
// multiscale (texforge's default). Lambertian shading pins down, per pixel, one thing well: the
// slope along the light's tilt t = (Lx, Ly) / |(Lx, Ly)| (a = t . grad h). The orthogonal slope b only
// enters at second order (through |n|), so it comes from integrability and a prior:
//  1. per pixel, given the current b, solve e sqrt(1 + a^2 + b^2) = Lz - s a for a exactly
//     (a quadratic; s = |(Lx, Ly)|, e = E / rho; shadows -> the terminator slope Lz / s; clamped);
//  2. integrate: the height whose slope along t best matches a, under an isotropic prior on the
//     height, solved in the Fourier domain (cv::dft, the image padded with flat ground against
//     wrap-around): H = conj(Dt) A / (|Dt|^2 + mu(w) |D|^2), Dt the central-difference symbol of
//     the derivative along t, |D|^2 the Laplacian symbol. mu is the noise-to-signal ratio of each
//     octave of frequencies, measured on the data: in A = Dt H + noise, the power near the
//     directions orthogonal to t (where Dt ~ 0) is noise, the power along t is signal. So each
//     scale gets its own Wiener regularization (an octave pyramid in the frequency domain): coarse
//     forms where the shading is reliable are integrated almost exactly, fine scales dominated by
//     noise or albedo texture are damped, and no scale is smoothed away by a fixed prior
//     (Tsai-Shah's propagation keeps the coarse forms and loses the detail, as the paper found).
//  3. optionally (`iterations` outer passes, default 1: on the Blender scenes more passes did not
//     help, see bench/results_weather_sfs.md) b = t_perp . grad h of that height, rho re-estimated,
//     back to 1.
// Cost: two FFTs of the padded image per pass, O(N log N), a few seconds for 16 Mpixel on 2 cores.
//
// Normal map: central differences of the height (one-sided at the border), slopes x `strength`,
// n = normalize(-gx, +gr, 1), RGB8 = round(255 (n * 0.5 + 0.5)).
//
// estimate_light_direction: tilt axis from the shading's gradient structure tensor (Pentland's
// linear shading: E - mean ~ -rho (L_xy . grad h), so for an isotropic surface the shading varies
// most along the tilt; 3:1 in power for a Gaussian surface). Its sign, which Lambertian shading
// alone cannot give (flipping L_xy and h gives the same image), from cast shadows: a shadow ends,
// on its side away from the light, in a sharp rise to lit ground, while towards the light it
// fades out over the occluder's terminator, so the mean derivative along the light over the lit
// pixels that touch a shadow is negative. Shadows: within 4% of the range above the 0.1th
// percentile (ambient light and inter-reflections lift them off zero); the cue is used when at
// least 0.1% of the image is in shadow and it is not split (|mean| > 5% of the mean magnitude),
// else a bump prior (peaks sharper than valleys: the derivative of E along the light is then
// positively skewed). On gentle bumps whose flanks never reach the terminator the cast-shadow cue
// is wrong (the shadow then starts with a sharp edge too): see bench/results_weather_sfs.md.
// Slant: cos = median(E) / E at the 99.5th percentile (flat ground ~ rho Lz, the most lit pixels
// face the light ~ rho). Zheng & Chellappa's moment formula (cos = 4 mu1 / sqrt(6 pi^2 mu2 -
// 48 mu1^2)) assumes a sphere's spread of normals; on surface textures it gave cos >= 1 (no
// answer) on 3 of the 6 Blender scenes and 3 of the 5 analytic ones, so it is not used.
#include <opencv2/core.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/error.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

constexpr float kMaxSlope = 10.f;

struct Grey {
  int w = 0, h = 0;
  std::vector<float> v;
  float at(int c, int r) const { return v[size_t(r) * w + c]; }
};

// Any 1/3/4-channel image -> linear grey f32; rejects empty, non-finite and constant images.
Grey to_grey(const Image& img, const char* who) {
  if (img.empty()) throw Error(std::string(who) + ": the shading image is empty");
  if (img.channels != 1 && img.channels != 3 && img.channels != 4)
    throw Error(std::string(who) + ": the shading must have 1, 3 or 4 channels");
  Grey g;
  g.w = img.width, g.h = img.height;
  g.v.resize(size_t(g.w) * g.h);
  const int ch = std::min(img.channels, 3);
  const bool srgb = img.color_space == ColorSpace::srgb && img.type != PixelType::f32;
  for (int r = 0; r < g.h; ++r) {
    for (int c = 0; c < g.w; ++c) {
      double s = 0;
      for (int k = 0; k < ch; ++k) {
        float x = 0;
        const size_t i = size_t(c) * img.channels + k;
        switch (img.type) {
          case PixelType::u8: x = img.row<uint8_t>(r)[i] / 255.f; break;
          case PixelType::u16: x = img.row<uint16_t>(r)[i] / 65535.f; break;
          case PixelType::f32: x = img.row<float>(r)[i]; break;
        }
        s += srgb ? srgb_to_linear(x) : x;
      }
      const float x = float(s / ch);
      if (!std::isfinite(x)) throw Error(std::string(who) + ": the shading has non-finite values");
      g.v[size_t(r) * g.w + c] = std::max(0.f, x);
    }
  }
  const auto [lo, hi] = std::minmax_element(g.v.begin(), g.v.end());
  if (!(*hi > 0.f) || *hi - *lo <= 1e-4f * *hi)
    throw Error(std::string(who) + ": the shading is constant (" + std::to_string(*lo) + "): nothing to recover");
  return g;
}

double mean_of(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += x;
  return s / double(v.size());
}

Vec3f checked_light(Vec3f l) {
  const float n = length(l);
  if (!(n > 0.f) || !std::isfinite(n)) throw Error("shape_from_shading: the light direction is zero or not finite");
  l = l * (1.f / n);
  if (!(l.z > 1e-3f)) throw Error("shape_from_shading: the light points away from the viewer (z <= 0)");
  return l;
}

template <typename F>
void rows_parallel(int h, int w, F&& f) {
  tbb::parallel_for(tbb::blocked_range<int>(0, h, std::max(1, 16384 / std::max(1, w))),
                    [&](const tbb::blocked_range<int>& rr) {
                      for (int r = rr.begin(); r != rr.end(); ++r) f(r);
                    });
}

// Central-difference slopes of a height (one-sided at the border).
inline float slope_c(const std::vector<float>& h, int w, int c, int r) {
  const float* row = h.data() + size_t(r) * w;
  if (w == 1) return 0.f;
  if (c == 0) return row[1] - row[0];
  if (c == w - 1) return row[c] - row[c - 1];
  return 0.5f * (row[c + 1] - row[c - 1]);
}
inline float slope_r(const std::vector<float>& h, int w, int H, int c, int r) {
  if (H == 1) return 0.f;
  auto at = [&](int rr) { return h[size_t(rr) * w + c]; };
  if (r == 0) return at(1) - at(0);
  if (r == H - 1) return at(r) - at(r - 1);
  return 0.5f * (at(r + 1) - at(r - 1));
}

// mean of n.z of the surface h (for the shading's scale).
double mean_nz(const std::vector<float>& h, int w, int H) {
  double s = 0;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < w; ++c) {
      const double gx = slope_c(h, w, c, r), gr = slope_r(h, w, H, c, r);
      s += 1.0 / std::sqrt(1.0 + gx * gx + gr * gr);
    }
  return s / (double(w) * H);
}

// ---- Tsai & Shah 1994 ---------------------------------------------------------------------------
std::vector<float> tsai_shah(const Grey& E, Vec3f L, double rho, int iterations) {
  const int w = E.w, H = E.h;
  const double ps = -L.x / L.z, qs = L.y / L.z;
  const double pqs = std::sqrt(1 + ps * ps + qs * qs);
  std::vector<float> Z(size_t(w) * H, 0.f), Zn(Z.size());
  // Per-pixel variance of Z: the authors' implementation's Kalman-style gain K = S f' / (W + f'^2 S),
  // S <- (1 - K f') S: the first step is a full Newton step, later ones shrink as the estimate firms
  // up (which keeps the Jacobi propagation from drifting).
  std::vector<float> S(Z.size(), 0.01f);
  constexpr double kW = 1e-8;
  for (int it = 0; it < iterations; ++it) {
    rows_parallel(H, w, [&](int r) {
      for (int c = 0; c < w; ++c) {
        const size_t i = size_t(r) * w + c;
        const double z = Z[i];
        const double zl = c > 0 ? Z[i - 1] : 0.0, zu = r > 0 ? Z[i - w] : 0.0;
        const double p = z - zl, q = z - zu;
        const double pq = std::sqrt(1 + p * p + q * q);
        const double num = 1 + p * ps + q * qs;
        double R = num / (pq * pqs), dR = (ps + qs) / (pq * pqs) - (p + q) * num / (pq * pq * pq * pqs);
        if (R < 0) R = 0;
        const double f = E.v[i] / rho - R;  // f(Z) = E - R(p, q)
        const double df = -dR;              // df/dZ(x,y): dp/dZ = dq/dZ = 1
        const double K = S[i] * df / (kW + df * df * S[i]);
        S[i] = float((1 - K * df) * S[i]);
        Zn[i] = float(z - K * f);
      }
    });
    std::swap(Z, Zn);
  }
  return Z;
}

// ---- multiscale -----------------------------------------------------------------------------------
// Slope along t from the shading, given the orthogonal slope b: e sqrt(1 + a^2 + b^2) = lz - s a.
inline float slope_along(float e, float b, float lz, float s) {
  const double c = 1.0 + double(b) * b;
  if (e <= 1e-4f) return std::min(kMaxSlope, lz / s);  // shadow: at least the terminator's slope
  // brightest possible at a* = -s c / lz: (lz - s a*) / sqrt(c + a*^2)
  const double astar = -s * c / lz;
  const double emax = (lz - s * astar) / std::sqrt(c + astar * astar);
  if (e >= emax) return float(std::max(-double(kMaxSlope), astar));
  // n.L(a) rises up to a* and falls after it, to 0 at the terminator lz / s: the root of
  // (e^2 - s^2) a^2 + 2 lz s a + e^2 c - lz^2 = 0 in [a*, lz / s] (the branch flat ground is on).
  const double A = double(e) * e - double(s) * s, B = 2.0 * lz * s, C = double(e) * e * c - double(lz) * lz;
  const double hi = lz / s;
  double a = (lz - e * std::sqrt(c)) / s;  // linearized, the fallback
  if (std::abs(A) < 1e-9) {
    a = -C / B;
  } else {
    const double disc = B * B - 4 * A * C;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      for (double x : {(-B + sq) / (2 * A), (-B - sq) / (2 * A)})
        if (x >= astar - 1e-9 && x <= hi + 1e-9) a = x;
    }
  }
  return float(std::clamp(a, -double(kMaxSlope), double(kMaxSlope)));
}

struct Spectrum {
  int W = 0, H = 0;       // padded size
  int m_c = 0, m_r = 0;   // where the image starts
};

// Height from the slope field a (along t, image-size), per-octave Wiener in the Fourier domain.
std::vector<float> integrate_along(const std::vector<float>& a, int w, int h, float tc, float tr) {
  Spectrum sp;
  const int pad_c = std::clamp(w / 8, 4, 256), pad_r = std::clamp(h / 8, 4, 256);
  sp.W = cv::getOptimalDFTSize(w + 2 * pad_c);
  sp.H = cv::getOptimalDFTSize(h + 2 * pad_r);
  sp.m_c = (sp.W - w) / 2, sp.m_r = (sp.H - h) / 2;
  cv::Mat in(sp.H, sp.W, CV_32F, cv::Scalar(0));
  for (int r = 0; r < h; ++r) std::copy_n(a.data() + size_t(r) * w, w, in.ptr<float>(r + sp.m_r) + sp.m_c);
  cv::Mat F;
  cv::dft(in, F, cv::DFT_COMPLEX_OUTPUT);

  // Frequency symbols.
  std::vector<float> sc(sp.W), sr(sp.H), lc(sp.W), lr(sp.H), wc(sp.W), wr(sp.H);
  for (int u = 0; u < sp.W; ++u) {
    const double om = 2 * std::numbers::pi * u / sp.W;
    sc[u] = float(std::sin(om)), lc[u] = float(4 * std::pow(std::sin(om / 2), 2));
    wc[u] = float(2 * std::numbers::pi * std::min(u, sp.W - u) / sp.W);
  }
  for (int v = 0; v < sp.H; ++v) {
    const double om = 2 * std::numbers::pi * v / sp.H;
    sr[v] = float(std::sin(om)), lr[v] = float(4 * std::pow(std::sin(om / 2), 2));
    wr[v] = float(2 * std::numbers::pi * std::min(v, sp.H - v) / sp.H);
  }
  // Octave rings: j = floor(log2(pi / |w|)), |w| in (0, pi*sqrt2].
  constexpr int kOct = 16;
  auto octave_of = [&](float om) {
    const float x = std::log2(float(std::numbers::pi) / std::max(om, 1e-6f));
    return std::clamp(int(std::floor(x)), 0, kOct - 1);
  };
  std::vector<double> noise(kOct, 0), nn(kOct, 0), signal(kOct, 0), ns(kOct, 0);
  for (int v = 0; v < sp.H; ++v) {
    const cv::Vec2f* f = F.ptr<cv::Vec2f>(v);
    for (int u = 0; u < sp.W; ++u) {
      const float om = std::hypot(wc[u], wr[v]);
      if (om <= 0) continue;
      const float cosang = (tc * wc[u] * (u <= sp.W / 2 ? 1 : -1) + tr * wr[v] * (v <= sp.H / 2 ? 1 : -1)) / om;
      const double p = double(f[u][0]) * f[u][0] + double(f[u][1]) * f[u][1];
      const int j = octave_of(om);
      const double c2 = double(cosang) * cosang;
      if (c2 < 0.0625) noise[j] += p, nn[j] += 1;
      else if (c2 > 0.5) signal[j] += p / c2, ns[j] += 1;
    }
  }
  // mu per octave = noise / signal power, floored; interpolated in log|w| between octave centres.
  std::vector<double> mu(kOct, 1.0);
  for (int j = 0; j < kOct; ++j) {
    if (nn[j] < 4 || ns[j] < 4) { mu[j] = j > 0 ? mu[j - 1] : 1e-3; continue; }
    const double N = noise[j] / nn[j], S = signal[j] / ns[j];
    mu[j] = std::clamp(N / std::max(S - N, 1e-12), 1e-3, 1e3);
  }
  auto mu_at = [&](float om) {
    const float x = std::log2(float(std::numbers::pi) / std::max(om, 1e-6f)) - 0.5f;  // centre of octave j at j + 0.5
    const int j0 = std::clamp(int(std::floor(x)), 0, kOct - 1), j1 = std::min(kOct - 1, j0 + 1);
    const float f = std::clamp(x - float(j0), 0.f, 1.f);
    return std::exp((1 - f) * std::log(mu[j0]) + f * std::log(mu[j1]));
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, sp.H, 16), [&](const tbb::blocked_range<int>& rr) {
    for (int v = rr.begin(); v != rr.end(); ++v) {
      cv::Vec2f* f = F.ptr<cv::Vec2f>(v);
      for (int u = 0; u < sp.W; ++u) {
        if (u == 0 && v == 0) { f[u] = {0, 0}; continue; }
        const float om = std::hypot(wc[u], wr[v]);
        const double dt = tc * sc[u] + tr * sr[v];  // Dt = i dt
        const double den = dt * dt + mu_at(om) * (lc[u] + lr[v]);
        // H = conj(i dt) A / den = -i dt A / den
        const double re = f[u][0], im = f[u][1];
        f[u] = {float(dt * im / den), float(-dt * re / den)};
      }
    }
  });
  cv::Mat out;
  cv::dft(F, out, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  std::vector<float> hgt(size_t(w) * h);
  for (int r = 0; r < h; ++r) std::copy_n(out.ptr<float>(r + sp.m_r) + sp.m_c, w, hgt.data() + size_t(r) * w);
  return hgt;
}

std::vector<float> multiscale(const Grey& E, Vec3f L, int iterations) {
  const int w = E.w, h = E.h;
  const float s = std::max(1e-3f, std::hypot(L.x, L.y)), lz = L.z;
  // t in (column, row): x right, rows down = -y.
  const float tc = s > 1e-3f ? L.x / s : 1.f, tr = s > 1e-3f ? -L.y / s : 0.f;
  const double Emean = mean_of(E.v);
  double rho = Emean / lz;
  std::vector<float> hgt(size_t(w) * h, 0.f), a(hgt.size());
  for (int it = 0; it < iterations; ++it) {
    const float inv_rho = float(1.0 / rho);
    rows_parallel(h, w, [&](int r) {
      for (int c = 0; c < w; ++c) {
        // a = t . grad h = tc gx + tr gr (n.L = (lz - s a) / |(.)|), b = t_perp . grad h (its sign
        // does not matter: only b^2 enters)
        const float b = it == 0 ? 0.f : -tr * slope_c(hgt, w, c, r) + tc * slope_r(hgt, w, h, c, r);
        a[size_t(r) * w + c] = slope_along(E.v[size_t(r) * w + c] * inv_rho, b, lz, s);
      }
    });
    hgt = integrate_along(a, w, h, tc, tr);
    rho = Emean / (lz * mean_nz(hgt, w, h));
  }
  return hgt;
}

Image normal_map(const std::vector<float>& hgt, int w, int h, float strength) {
  Image n = make_image(w, h, 3, PixelType::u8, ColorSpace::linear);
  rows_parallel(h, w, [&](int r) {
    uint8_t* o = n.row<uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      const float gx = strength * slope_c(hgt, w, c, r), gr = strength * slope_r(hgt, w, h, c, r);
      const float inv = 1.f / std::sqrt(gx * gx + gr * gr + 1.f);
      const float v[3] = {-gx * inv, gr * inv, inv};
      for (int k = 0; k < 3; ++k) o[3 * c + k] = uint8_t(std::lround(std::clamp(v[k] * 0.5f + 0.5f, 0.f, 1.f) * 255.f));
    }
  });
  return n;
}

}  // namespace

Vec3f estimate_light_direction(const Image& shading) {
  const Grey E = to_grey(shading, "estimate_light_direction");
  const int w = E.w, h = E.h;
  if (w < 3 || h < 3) throw Error("estimate_light_direction: the shading must be at least 3 x 3 pixels");
  // Shadows: within 4% of the range above the darkest percent (ambient light and
  // inter-reflections lift them off zero).
  std::vector<float> sorted = E.v;
  auto pct = [&](double p) {
    const size_t k = std::min(sorted.size() - 1, size_t(p * double(sorted.size())));
    std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(k), sorted.end());
    return double(sorted[k]);
  };
  const double hi_e = pct(0.995), med = pct(0.5), lo_e = pct(0.001);
  const float shadow_thr = float(lo_e + 0.04 * (hi_e - lo_e));
  // Structure tensor (image space x right, y up) and shadow bookkeeping.
  double jxx = 0, jxy = 0, jyy = 0;
  std::vector<float> ex(E.v.size(), 0.f), ey(E.v.size(), 0.f);
  std::vector<uint8_t> near_shadow(E.v.size(), 0);
  size_t shadows = 0;
  for (int r = 1; r + 1 < h; ++r)
    for (int c = 1; c + 1 < w; ++c) {
      const size_t i = size_t(r) * w + c;
      const float gx = 0.5f * (E.v[i + 1] - E.v[i - 1]);
      const float gy = 0.5f * (E.v[i - w] - E.v[i + w]);  // y up
      ex[i] = gx, ey[i] = gy;
      jxx += double(gx) * gx, jxy += double(gx) * gy, jyy += double(gy) * gy;
      bool ns = false;
      for (int dr = -1; dr <= 1 && !ns; ++dr)
        for (int dc = -1; dc <= 1; ++dc)
          if (E.v[i + dr * w + dc] < shadow_thr) { ns = true; break; }
      near_shadow[i] = ns;
      shadows += E.v[i] < shadow_thr;
    }
  // Major eigenvector of [[jxx, jxy], [jxy, jyy]].
  const double ang = 0.5 * std::atan2(2 * jxy, jxx - jyy);
  double vx = std::cos(ang), vy = std::sin(ang);
  // Sign.
  const size_t interior = size_t(w - 2) * (h - 2);
  double edge = 0, edge_abs = 0, m3 = 0;
  for (int r = 1; r + 1 < h; ++r)
    for (int c = 1; c + 1 < w; ++c) {
      const size_t i = size_t(r) * w + c;
      const double d = vx * ex[i] + vy * ey[i];
      if (near_shadow[i]) {
        if (E.v[i] >= shadow_thr) edge += d, edge_abs += std::abs(d);
      } else {
        m3 += d * d * d;
      }
    }
  bool flip = false;
  if (double(shadows) >= 0.001 * double(interior) && edge_abs > 0 && std::abs(edge) > 0.05 * edge_abs)
    flip = edge > 0;  // the sharp edges that end cast shadows rise away from the light
  else
    flip = m3 < 0;    // bumps: the shading's derivative along the light is positively skewed
  if (flip) vx = -vx, vy = -vy;
  // Slant.
  const double ratio = med / std::max(1e-12, hi_e);
  double cos_slant = ratio;
  cos_slant = std::clamp(cos_slant, 0.1, 0.995);
  const double sin_slant = std::sqrt(1 - cos_slant * cos_slant);
  return Vec3f{float(vx * sin_slant), float(vy * sin_slant), float(cos_slant)};
}

SfsResult shape_from_shading(const Image& shading, const SfsOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const Grey E = to_grey(shading, "shape_from_shading");
  if (options.iterations < 0) throw Error("shape_from_shading: iterations must be >= 0");
  if (!(options.strength > 0.f) || !std::isfinite(options.strength))
    throw Error("shape_from_shading: strength must be a positive number");
  SfsResult res;
  res.light = checked_light(options.light ? *options.light : estimate_light_direction(shading));
  const double rho = mean_of(E.v) / res.light.z;
  std::vector<float> hgt;
  switch (options.method) {
    case SfsMethod::tsai_shah: hgt = tsai_shah(E, res.light, rho, options.iterations ? options.iterations : 5); break;
    case SfsMethod::multiscale: hgt = multiscale(E, res.light, options.iterations ? options.iterations : 1); break;
  }
  const double m = mean_of(hgt);
  for (float& x : hgt) x = float(x - m);
  res.height = make_image(E.w, E.h, 1, PixelType::f32, ColorSpace::linear);
  for (int r = 0; r < E.h; ++r) std::copy_n(hgt.data() + size_t(r) * E.w, E.w, res.height.row<float>(r));
  res.normal = normal_map(hgt, E.w, E.h, options.strength);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace texforge
