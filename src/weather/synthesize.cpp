// Weathered textures on a mesh: degree-guided by-example synthesis on the UV atlas.
//
// Every atlas texel is a surface point p with a normal n, a tangent frame and a weathering degree
// d (the vertex degrees interpolated). Its colour, relief slope and height are drawn from the
// sample's texels of matching degree, as a function of (p, n, d) only: two sides of a chart
// border (the same p, n, d) get the same values, so the result is seamless whatever the atlas.
//  - Triplanar: p is projected on the three axis planes (in sample pixels: p / texel_size), the
//    results blended by the normal's sharpened components |n_a|^4.
//  - On each plane, stochastic tiling (the idea of Heitz & Neyret 2018, "High-performance
//    by-example noise using a histogram-preserving blending operator"): a triangle lattice of
//    cell size `cell`; each lattice vertex shows a randomly rotated patch of the sample, centred on
//    a random one of the sample's candidate centres of the wanted degree; a point is the
//    variance-preserving blend of its triangle's three patches (mean + sum w_i (s_i - mean) /
//    sqrt(sum w_i^2); slopes with mean 0, as the patches are randomly rotated), so patches never
//    repeat on a grid and the blend keeps the contrast. Colours blend in a Gaussianized space (PCA
//    axes, each through its rank -> normal transform, and back), so blends keep the sample's
//    histogram; blends of independent tilings (bins, planes) are variance-preserving too.
//  - Degree guidance: the sample's degree map, box-filtered over a patch, sorts candidate
//    centres into kBins bins over [0, 1] (empty bins borrow the nearest filled one, counted in the
//    result). At each point every bin's tiling is a candidate, weighted by how closely the sample
//    degree it shows there (the degree map through the same patches) matches the texel's degree,
//    so texels show sample texels of their own degree (see tile_degree).
//  - Normals: the sample's tangent-space normal map as slopes (m.x / m.z, m.y / m.z) = -grad h, in
//    the sample's own (x right, y up) frame, rotated with its patch, laid on each projection plane's
//    axes (projected onto the surface's tangent plane) and added to n: n' = normalize(n + slope).
//    n' is then written in the texel's MikkTSpace tangent frame (glTF convention).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>

#include <Eigen/Dense>
#include <boost/math/special_functions/erf.hpp>
#include <tbb/parallel_for.h>

#include "core/error.hpp"
#include "raster/texels.hpp"
#include "weather/weather.hpp"

namespace texforge {
namespace {

constexpr int kBins = 8;
// Lattice cell = the sample's short side / kCellDivisor. Measured on the plate of
// bench/weather_e2e.sh (degree_error 4: 0.112, 8: 0.086, 16: 0.067): smaller patches match the
// degree better but carry less of the sample's structure (16 shows the lattice); 8 in between.
constexpr int kCellDivisor = 8;

// Heitz & Neyret's histogram-preserving blend needs Gaussian inputs: the sample's colours are
// decorrelated (PCA of linear RGB) and each axis mapped through its own rank -> standard normal
// transform; blends happen there and come back through the inverse (a quantile table per axis),
// so blended texels keep the sample's colour histogram (rust and paint, not their beige mean).
struct ColourGaussianizer {
  static constexpr int kLevels = 1024;
  Vec3f mean{0, 0, 0};
  float axes[3][3] = {};                    // rows: principal axes (unit)
  std::array<std::vector<float>, 3> quantile;  // per axis, kLevels values at u = (j + 0.5) / kLevels

  // Fits the transform to `linear` and replaces every colour by its Gaussian-space value.
  void fit_and_apply(std::vector<Vec3f>& linear) {
    const size_t n = linear.size();
    Eigen::Vector3d mu = Eigen::Vector3d::Zero();
    for (const Vec3f& a : linear) mu += Eigen::Vector3d(a.x, a.y, a.z);
    mu /= double(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Vec3f& a : linear) {
      const Eigen::Vector3d d = Eigen::Vector3d(a.x, a.y, a.z) - mu;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / double(n));
    mean = {float(mu.x()), float(mu.y()), float(mu.z())};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) axes[k][c] = float(eig.eigenvectors()(c, k));
    std::vector<std::pair<float, uint32_t>> order(n);
    std::array<std::vector<float>, 3> g;
    for (int k = 0; k < 3; ++k) {
      for (size_t i = 0; i < n; ++i) order[i] = {project(linear[i], k), uint32_t(i)};
      std::sort(order.begin(), order.end());
      quantile[size_t(k)].resize(kLevels);
      for (int j = 0; j < kLevels; ++j)
        quantile[size_t(k)][size_t(j)] = order[std::min(n - 1, size_t((j + 0.5) / kLevels * double(n)))].first;
      g[size_t(k)].resize(n);
      for (size_t r = 0; r < n; ++r) g[size_t(k)][order[r].second] = gaussian_of((double(r) + 0.5) / double(n));
    }
    for (size_t i = 0; i < n; ++i) linear[i] = {g[0][i], g[1][i], g[2][i]};
  }
  float project(Vec3f a, int k) const {
    const Vec3f d = a - mean;
    return axes[k][0] * d.x + axes[k][1] * d.y + axes[k][2] * d.z;
  }
  static float gaussian_of(double u) { return float(std::sqrt(2.0) * boost::math::erf_inv(2 * u - 1)); }
  // Gaussian-space colour -> linear RGB.
  Vec3f inverse(Vec3f g) const {
    float c[3];
    for (int k = 0; k < 3; ++k) {
      const double gk = k == 0 ? g.x : k == 1 ? g.y : g.z;
      const double u = 0.5 * std::erfc(-gk / std::sqrt(2.0));  // the normal CDF
      const double x = std::clamp(u * kLevels - 0.5, 0.0, double(kLevels - 1));
      const int j = std::min(int(x), kLevels - 2);
      const float f = float(x - j);
      c[k] = quantile[size_t(k)][size_t(j)] * (1 - f) + quantile[size_t(k)][size_t(j) + 1] * f;
    }
    Vec3f out = mean;
    for (int k = 0; k < 3; ++k) out = out + Vec3f{axes[k][0], axes[k][1], axes[k][2]} * c[k];
    return out;
  }
};

// The sample, as plain float planes (row-major, row 0 = top).
struct PreparedSample {
  ColourGaussianizer colour;
  int w = 0, h = 0;
  std::vector<Vec3f> albedo;   // the albedo in Gaussian space (see ColourGaussianizer)
  std::vector<Vec2f> slope;    // -grad h in the (x right, y up) frame, per pixel
  std::vector<float> height;   // empty when the sample has none
  std::vector<float> degree;   // the sample's degree map
  float height_min = 0, height_max = 0;
  int cell = 16;               // lattice cell, in sample pixels
  std::array<std::vector<Vec2f>, kBins> centres;  // candidate patch centres per degree bin (x, y_up)
  std::array<Vec3f, kBins> mean_albedo{};
  std::array<float, kBins> mean_height{};
  int bins_borrowed = 0;
};

float channel(const Image& im, int x, int y, int c) {
  const size_t i = size_t(x) * size_t(im.channels) + size_t(std::min(c, im.channels - 1));
  switch (im.type) {
    case PixelType::u8: return float(im.row<uint8_t>(y)[i]) / 255.f;
    case PixelType::u16: return float(im.row<uint16_t>(y)[i]) / 65535.f;
    case PixelType::f32: return im.row<float>(y)[i];
  }
  return 0;
}

void check_sample(const WeatherSample& s) {
  if (s.albedo.empty()) throw Error("weather sample: the albedo image is empty");
  if (s.normal.empty()) throw Error("weather sample: the normal map is empty");
  if (s.degree.empty()) throw Error("weather sample: the degree map is empty");
  auto same = [&](const Image& im, const char* what) {
    if (!im.empty() && (im.width != s.albedo.width || im.height != s.albedo.height))
      throw Error(std::string("weather sample: the ") + what + " is " + std::to_string(im.width) + "x" +
                  std::to_string(im.height) + ", the albedo " + std::to_string(s.albedo.width) + "x" +
                  std::to_string(s.albedo.height) + ": all maps must have one size");
  };
  same(s.normal, "normal map");
  same(s.degree, "degree map");
  same(s.height, "height map");
  if (s.albedo.width < 16 || s.albedo.height < 16)
    throw Error("weather sample: " + std::to_string(s.albedo.width) + "x" + std::to_string(s.albedo.height) +
                " is too small to synthesize from (at least 16x16)");
  if (s.normal.channels < 3) throw Error("weather sample: the normal map must have 3 channels");
  if (!(s.texel_size >= 0) || !std::isfinite(s.texel_size)) throw Error("weather sample: texel size must be >= 0");
}

// Box mean of a float plane over a (2r+1)^2 window (clamped at the borders), by summed-area table.
std::vector<float> box_mean(const std::vector<float>& v, int w, int h, int r) {
  std::vector<double> sat(size_t(w + 1) * size_t(h + 1), 0.0);
  for (int y = 0; y < h; ++y) {
    double row = 0;
    for (int x = 0; x < w; ++x) {
      row += v[size_t(y) * size_t(w) + size_t(x)];
      sat[size_t(y + 1) * size_t(w + 1) + size_t(x + 1)] = sat[size_t(y) * size_t(w + 1) + size_t(x + 1)] + row;
    }
  }
  std::vector<float> out(v.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1), y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
      auto S = [&](int xx, int yy) { return sat[size_t(yy) * size_t(w + 1) + size_t(xx)]; };
      const double sum = S(x1, y1) - S(x0, y1) - S(x1, y0) + S(x0, y0);
      out[size_t(y) * size_t(w) + size_t(x)] = float(sum / double((x1 - x0) * (y1 - y0)));
    }
  return out;
}

PreparedSample prepare_sample(const WeatherSample& s) {
  check_sample(s);
  PreparedSample p;
  p.w = s.albedo.width, p.h = s.albedo.height;
  const size_t n = size_t(p.w) * size_t(p.h);
  p.albedo.resize(n), p.slope.resize(n);
  std::vector<float>& degree = p.degree;
  degree.resize(n);
  const bool srgb = s.albedo.color_space == ColorSpace::srgb && s.albedo.type != PixelType::f32;
  for (int y = 0; y < p.h; ++y)
    for (int x = 0; x < p.w; ++x) {
      const size_t i = size_t(y) * size_t(p.w) + size_t(x);
      Vec3f a{channel(s.albedo, x, y, 0), channel(s.albedo, x, y, 1), channel(s.albedo, x, y, 2)};
      if (srgb) a = {srgb_to_linear(a.x), srgb_to_linear(a.y), srgb_to_linear(a.z)};
      p.albedo[i] = a;
      const float mx = 2 * channel(s.normal, x, y, 0) - 1, my = 2 * channel(s.normal, x, y, 1) - 1,
                  mz = std::max(0.05f, 2 * channel(s.normal, x, y, 2) - 1);
      p.slope[i] = {mx / mz, my / mz};
      const float d = channel(s.degree, x, y, 0);
      if (!std::isfinite(d) || d < -1e-4f || d > 1 + 1e-4f)
        throw Error("weather sample: degree map value " + std::to_string(d) + " at pixel (" + std::to_string(x) + ", " +
                    std::to_string(y) + ") is outside [0, 1]");
      degree[i] = std::clamp(d, 0.f, 1.f);
    }
  p.colour.fit_and_apply(p.albedo);
  if (!s.height.empty()) {
    p.height.resize(n);
    for (int y = 0; y < p.h; ++y)
      for (int x = 0; x < p.w; ++x) p.height[size_t(y) * size_t(p.w) + size_t(x)] = channel(s.height, x, y, 0);
    const auto [lo, hi] = std::minmax_element(p.height.begin(), p.height.end());
    p.height_min = *lo, p.height_max = *hi;
  }

  // Lattice cell (see kCellDivisor); the candidate region keeps one cell of margin on every side.
  p.cell = std::max(6, std::min(p.w, p.h) / kCellDivisor);
  const int margin = p.cell + 1;
  const std::vector<float> local = box_mean(degree, p.w, p.h, std::max(1, p.cell / 2));
  const int stride = std::max(1, p.cell / 6);
  std::array<double, kBins> count{};
  std::array<Vec3d, kBins> sum_albedo{};
  std::array<double, kBins> sum_height{};
  for (int y = margin; y < p.h - margin; y += stride)
    for (int x = margin; x < p.w - margin; x += stride) {
      const size_t i = size_t(y) * size_t(p.w) + size_t(x);
      const int b = std::clamp(int(std::lround(local[i] * float(kBins - 1))), 0, kBins - 1);
      p.centres[size_t(b)].push_back({float(x) + 0.5f, float(p.h - y) - 0.5f});
    }
  // Bin means over every pixel of the bin's local degree (the blend's "mean").
  for (size_t i = 0; i < n; ++i) {
    const int b = std::clamp(int(std::lround(local[i] * float(kBins - 1))), 0, kBins - 1);
    count[size_t(b)] += 1;
    sum_albedo[size_t(b)] = sum_albedo[size_t(b)] + to_double(p.albedo[i]);
    if (!p.height.empty()) sum_height[size_t(b)] += p.height[i];
  }
  int filled = 0;
  for (int b = 0; b < kBins; ++b) filled += !p.centres[size_t(b)].empty();
  if (filled == 0) throw Error("weather sample: no patch fits inside the sample (too small)");
  for (int b = 0; b < kBins; ++b) {
    if (count[size_t(b)] > 0) {
      const double c = count[size_t(b)];
      p.mean_albedo[size_t(b)] = {float(sum_albedo[size_t(b)].x / c), float(sum_albedo[size_t(b)].y / c),
                                  float(sum_albedo[size_t(b)].z / c)};
      p.mean_height[size_t(b)] = float(sum_height[size_t(b)] / c);
    }
  }
  // Empty bins borrow the nearest filled bin (ties: the lower one).
  std::array<int, kBins> source{};
  for (int b = 0; b < kBins; ++b) {
    int best = -1;
    for (int d = 0; d < kBins && best < 0; ++d) {
      if (b - d >= 0 && !p.centres[size_t(b - d)].empty()) best = b - d;
      else if (b + d < kBins && !p.centres[size_t(b + d)].empty()) best = b + d;
    }
    source[size_t(b)] = best;
  }
  for (int b = 0; b < kBins; ++b)
    if (p.centres[size_t(b)].empty()) {
      const size_t s2 = size_t(source[size_t(b)]);
      p.centres[size_t(b)] = p.centres[s2];
      p.mean_albedo[size_t(b)] = p.mean_albedo[s2];
      p.mean_height[size_t(b)] = p.mean_height[s2];
      ++p.bins_borrowed;
    }
  return p;
}

uint32_t hash3(int32_t a, int32_t b, uint32_t c) {
  uint32_t h = uint32_t(a) * 0x8da6b343u ^ uint32_t(b) * 0xd8163841u ^ c * 0xcb1ab31fu;
  h ^= h >> 16, h *= 0x7feb352du, h ^= h >> 15, h *= 0x846ca68bu, h ^= h >> 16;
  return h;
}

// What one sample point holds.
struct Texel {
  Vec3f albedo{0, 0, 0};
  Vec2f slope{0, 0};
  float height = 0;
};

// A blend of tilings: the mean (of the bins' means) and the deviation from it, kept apart so that
// blending several independent tilings (bins, projection planes) can keep the deviation's
// contrast: sum w_i dev_i / sqrt(sum w_i^2) (the variance-preserving blend once more).
struct Blend {
  Vec3f albedo_mean{0, 0, 0}, albedo_dev{0, 0, 0};
  float height_mean = 0, height_dev = 0;
  Vec2f slope{0, 0};   // a deviation (its mean is 0)
  float degree = 0;    // the sample degree the blend shows (the degree map through the same patches)
};

// Nearest-pixel degree at (x, y_up) in sample pixels (clamped).
float degree_at(const PreparedSample& s, float x, float yup) {
  const int ix = std::clamp(int(x), 0, s.w - 1), iy = std::clamp(int(float(s.h) - yup), 0, s.h - 1);
  return s.degree[size_t(iy) * size_t(s.w) + size_t(ix)];
}

// Bilinear lookup at (x, y_up) in sample pixels (clamped to the sample).
Texel lookup(const PreparedSample& s, float x, float yup) {
  const float fx = std::clamp(x - 0.5f, 0.f, float(s.w - 1)), fy = std::clamp(float(s.h) - yup - 0.5f, 0.f, float(s.h - 1));
  const int x0 = std::min(int(fx), s.w - 2 < 0 ? 0 : s.w - 2), y0 = std::min(int(fy), s.h - 2 < 0 ? 0 : s.h - 2);
  const float ax = fx - float(x0), ay = fy - float(y0);
  const size_t i00 = size_t(y0) * size_t(s.w) + size_t(x0), i10 = i00 + 1, i01 = i00 + size_t(s.w), i11 = i01 + 1;
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
  Texel t;
  t.albedo = s.albedo[i00] * w00 + s.albedo[i10] * w10 + s.albedo[i01] * w01 + s.albedo[i11] * w11;
  t.slope = s.slope[i00] * w00 + s.slope[i10] * w10 + s.slope[i01] * w01 + s.slope[i11] * w11;
  if (!s.height.empty()) t.height = s.height[i00] * w00 + s.height[i10] * w10 + s.height[i01] * w01 + s.height[i11] * w11;
  return t;
}

// The triangle lattice around plane point q (sample pixels): its three vertices, their blend
// weights and, per vertex, the random patch rotation; the patch centre depends on the bin.
struct Lattice {
  int vid[3][2];
  float w[3];
  float ex[3], ey[3];   // q relative to each vertex (plane pixels)
  uint32_t hash[3];
  float gain = 1;       // 1 / sqrt(sum w^2): the variance-preserving blend
};

Lattice lattice_at(const PreparedSample& s, Vec2f q, uint32_t axis_seed) {
  // Skew q (in cells) so the lattice's triangles become half unit squares.
  const float k = 1.f / float(s.cell);
  const float u = q.x * k, v = q.y * k;
  const float su = u - v * 0.57735027f, sv = v * 1.15470054f;
  const float bu = std::floor(su), bv = std::floor(sv);
  const float fu = su - bu, fv = sv - bv;
  const int iu = int(bu), iv = int(bv);
  Lattice L;
  if (fu + fv < 1) {
    L.vid[0][0] = iu, L.vid[0][1] = iv, L.w[0] = 1 - fu - fv;
    L.vid[1][0] = iu + 1, L.vid[1][1] = iv, L.w[1] = fu;
    L.vid[2][0] = iu, L.vid[2][1] = iv + 1, L.w[2] = fv;
  } else {
    L.vid[0][0] = iu + 1, L.vid[0][1] = iv + 1, L.w[0] = fu + fv - 1;
    L.vid[1][0] = iu + 1, L.vid[1][1] = iv, L.w[1] = 1 - fv;
    L.vid[2][0] = iu, L.vid[2][1] = iv + 1, L.w[2] = 1 - fu;
  }
  float w2 = 0;
  for (int i = 0; i < 3; ++i) {
    L.hash[i] = hash3(L.vid[i][0], L.vid[i][1], axis_seed);
    // The lattice vertex in plane pixels (unskewed).
    const float vu = (float(L.vid[i][0]) + float(L.vid[i][1]) * 0.5f) * float(s.cell);
    const float vv = float(L.vid[i][1]) * 0.8660254f * float(s.cell);
    L.ex[i] = q.x - vu, L.ey[i] = q.y - vv;
    w2 += L.w[i] * L.w[i];
  }
  L.gain = 1.f / std::sqrt(std::max(w2, 1e-8f));
  return L;
}

// Vertex i's patch in bin `bin`: a random centre of the bin and a random rotation (both drawn
// per vertex and bin, so the bins' patches are independent), and the sample position q maps to.
struct Patch {
  Vec2f point;
  float cs, sn;
};
Patch patch_point(const PreparedSample& s, const Lattice& L, int i, int bin) {
  const std::vector<Vec2f>& centres = s.centres[size_t(bin)];
  const uint32_t h = hash3(int32_t(L.hash[i]), bin, 0x27d4eb2fu);
  const Vec2f c = centres[h % centres.size()];
  const float angle = float(hash3(int32_t(h), bin, 0x5bd1e995u) >> 8) * (6.2831853f / 16777216.f);
  const float cs = std::cos(angle), sn = std::sin(angle);
  return {{c.x + cs * L.ex[i] - sn * L.ey[i], c.y + sn * L.ex[i] + cs * L.ey[i]}, cs, sn};
}

// The degree bin `bin`'s tiling shows at this lattice point: the sample's degree under it.
float bin_degree(const PreparedSample& s, const Lattice& L, int bin) {
  float d = 0;
  for (int i = 0; i < 3; ++i) {
    if (L.w[i] <= 0) continue;
    const Vec2f pt = patch_point(s, L, i, bin).point;
    d += L.w[i] * degree_at(s, pt.x, pt.y);
  }
  return d;
}

// The variance-preserving blend of bin `bin`'s three patches.
Blend bin_texel(const PreparedSample& s, const Lattice& L, int bin) {
  Blend out;
  out.albedo_mean = s.mean_albedo[size_t(bin)], out.height_mean = s.mean_height[size_t(bin)];
  for (int i = 0; i < 3; ++i) {
    if (L.w[i] <= 0) continue;
    const Patch pt = patch_point(s, L, i, bin);
    const Texel t = lookup(s, pt.point.x, pt.point.y);
    // The patch is rotated in the sample: its slopes come back rotated the other way.
    const Vec2f sl{pt.cs * t.slope.x + pt.sn * t.slope.y, -pt.sn * t.slope.x + pt.cs * t.slope.y};
    out.albedo_dev = out.albedo_dev + (t.albedo - out.albedo_mean) * L.w[i];
    out.slope = out.slope + sl * L.w[i];
    out.height_dev += (t.height - out.height_mean) * L.w[i];
  }
  out.albedo_dev = out.albedo_dev * L.gain;
  out.slope = out.slope * L.gain;
  out.height_dev *= L.gain;
  return out;
}

// Degree-guided: every bin's tiling is a candidate; each is weighted by how well the sample
// degree it shows here matches the wanted degree d (a Gaussian of width kSigma), so the texel
// shows sample texels of its own degree wherever some bin has them. Smooth in q and d.
constexpr float kSigma = 0.08f;
Blend tile_degree(const PreparedSample& s, Vec2f q, float d, uint32_t axis_seed) {
  const Lattice L = lattice_at(s, q, axis_seed);
  float wb[kBins], best = 1e30f;
  float shown[kBins];
  for (int b = 0; b < kBins; ++b) {
    shown[b] = bin_degree(s, L, b);
    const float e = shown[b] - d;
    wb[b] = e * e;
    best = std::min(best, wb[b]);
  }
  float wsum = 0;
  for (int b = 0; b < kBins; ++b) {
    // Relative to the best match, so some bin always carries the texel.
    wb[b] = std::exp(-(wb[b] - best) / (2 * kSigma * kSigma));
    if (wb[b] < 1e-3f) wb[b] = 0;
    wsum += wb[b];
  }
  Blend t;
  float w2 = 0;
  for (int b = 0; b < kBins; ++b) {
    if (wb[b] == 0) continue;
    const float w = wb[b] / wsum;
    const Blend x = bin_texel(s, L, b);
    t.albedo_mean = t.albedo_mean + x.albedo_mean * w, t.height_mean += x.height_mean * w;
    t.albedo_dev = t.albedo_dev + x.albedo_dev * w, t.height_dev += x.height_dev * w;
    t.slope = t.slope + x.slope * w;
    t.degree += shown[b] * w;
    w2 += w * w;
  }
  const float g = 1.f / std::sqrt(std::max(w2, 1e-8f));
  t.albedo_dev = t.albedo_dev * g, t.height_dev *= g, t.slope = t.slope * g;
  return t;
}

void check_mesh(const Mesh& mesh, const std::vector<float>& degrees) {
  if (mesh.triangles.empty()) throw Error("weather: the mesh has no faces");
  if (mesh.uv.empty()) throw Error("weather: the mesh has no UV atlas (unwrap it first)");
  if (mesh.normal.empty() || mesh.tangent.empty()) throw Error("weather: the mesh needs normals and tangents");
  if (degrees.size() != mesh.positions.size())
    throw Error("weather: " + std::to_string(degrees.size()) + " degrees for " + std::to_string(mesh.positions.size()) +
                " vertices");
  for (size_t i = 0; i < degrees.size(); ++i)
    if (!std::isfinite(degrees[i]) || degrees[i] < 0 || degrees[i] > 1)
      throw Error("weather: vertex " + std::to_string(i) + " has degree " + std::to_string(degrees[i]) +
                  ", outside [0, 1]");
}

}  // namespace

SynthesisResult synthesize_weathered(const Mesh& mesh, const std::vector<float>& vertex_degrees,
                                     const WeatherSample& sample, const SynthesisOptions& options,
                                     const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  check_mesh(mesh, vertex_degrees);
  const int W = options.texture_size;
  if (W < 16 || W > 16384) throw Error("weather: texture size " + std::to_string(W) + " is outside 16..16384");
  const PreparedSample s = prepare_sample(sample);
  double texel_size = sample.texel_size;
  if (texel_size == 0) {
    const Bounds b = bounds(mesh);
    const Vec3f e = b.max - b.min;
    texel_size = std::sqrt(double(dot(e, e))) / 4.0 / double(s.w);
  }
  if (!(texel_size > 0)) throw Error("weather: the mesh has zero extent");
  const float inv_ts = float(1.0 / texel_size);

  SynthesisResult r;
  r.base_color = make_image(W, W, 3, PixelType::u8, ColorSpace::srgb);
  r.normal = make_image(W, W, 3, PixelType::u8, ColorSpace::linear);
  const bool with_height = !s.height.empty();
  if (with_height) r.height = make_image(W, W, 1, PixelType::u16, ColorSpace::linear);
  std::vector<uint8_t> mask(size_t(W) * size_t(W), 0);
  std::vector<float> texel_degree(size_t(W) * size_t(W), -1.f);
  std::vector<float> texel_error(size_t(W) * size_t(W), 0.f);
  const float hspan = s.height_max - s.height_min;

  report(progress, "synthesize", 0);
  for_each_texel_tile(
      mesh, W, W, 1,
      [&](const TexelTile& tile) {
        for (size_t k = 0; k < tile.texel.size(); ++k) {
          const uint32_t ti = tile.texel[k];
          const TexelSample& ts = tile.samples[tile.start[k]];
          const size_t f = ts.face;
          const float b1 = ts.w1, b2 = ts.w2, b0 = 1 - b1 - b2;
          const Tri& tri = mesh.triangles[f];
          const Vec3f p = mesh.positions[tri[0]] * b0 + mesh.positions[tri[1]] * b1 + mesh.positions[tri[2]] * b2;
          const Vec3f n = normalized(mesh.normal.at(f, 0) * b0 + mesh.normal.at(f, 1) * b1 + mesh.normal.at(f, 2) * b2);
          const Vec4f t4a = mesh.tangent.at(f, 0), t4b = mesh.tangent.at(f, 1), t4c = mesh.tangent.at(f, 2);
          Vec3f t = Vec3f{t4a.x, t4a.y, t4a.z} * b0 + Vec3f{t4b.x, t4b.y, t4b.z} * b1 + Vec3f{t4c.x, t4c.y, t4c.z} * b2;
          t = t - n * dot(n, t);
          const float tl = std::sqrt(dot(t, t));
          t = tl > 1e-12f ? t * (1 / tl) : Vec3f{0, 0, 0};
          const Vec3f bt = cross(n, t) * (t4a.w < 0 ? -1.f : 1.f);
          const float d = std::clamp(vertex_degrees[tri[0]] * b0 + vertex_degrees[tri[1]] * b1 + vertex_degrees[tri[2]] * b2, 0.f, 1.f);

          // Triplanar weights and the three planes' axes (e1 x e2 = the outward axis).
          const float ax[3] = {std::abs(n.x), std::abs(n.y), std::abs(n.z)};
          float wa[3], wsum = 0;
          for (int a = 0; a < 3; ++a) wa[a] = std::pow(std::max(ax[a] - 0.2f, 0.f), 4.f), wsum += wa[a];
          if (!(wsum > 0)) wa[0] = wa[1] = wa[2] = 1.f / 3.f, wsum = 1;
          Vec3f albedo_mean{0, 0, 0}, albedo_dev{0, 0, 0}, slope3{0, 0, 0};
          float height_mean = 0, height_dev = 0, w2 = 0, shown_degree = 0;
          for (int a = 0; a < 3; ++a) {
            const float w = wa[a] / wsum;
            if (w < 1e-3f) continue;
            const float sg = (a == 0 ? n.x : a == 1 ? n.y : n.z) < 0 ? -1.f : 1.f;
            Vec3f e1, e2;
            if (a == 0) e1 = {0, 0, -sg}, e2 = {0, 1, 0};
            else if (a == 1) e1 = {1, 0, 0}, e2 = {0, 0, -sg};
            else e1 = {sg, 0, 0}, e2 = {0, 1, 0};
            const Vec2f q{dot(p, e1) * inv_ts, dot(p, e2) * inv_ts};
            const Blend tx = tile_degree(s, q, d, options.seed * 3u + uint32_t(a));
            albedo_mean = albedo_mean + tx.albedo_mean * w, albedo_dev = albedo_dev + tx.albedo_dev * w;
            height_mean += tx.height_mean * w, height_dev += tx.height_dev * w;
            const Vec3f e1t = e1 - n * dot(n, e1), e2t = e2 - n * dot(n, e2);
            slope3 = slope3 + (e1t * tx.slope.x + e2t * tx.slope.y) * w;
            shown_degree += tx.degree * w;
            w2 += w * w;
          }
          // The planes' tilings are independent: their deviations blend variance-preserving too.
          const float g = 1.f / std::sqrt(std::max(w2, 1e-8f));
          const Vec3f albedo = s.colour.inverse(albedo_mean + albedo_dev * g);
          const float height = height_mean + height_dev * g;
          slope3 = slope3 * g;
          const Vec3f np = normalized(n + slope3);
          Vec3f m{dot(np, t), dot(np, bt), dot(np, n)};
          m = normalized(m);
          uint8_t* c = r.base_color.data.data() + size_t(ti) * 3;
          c[0] = uint8_t(std::lround(std::clamp(linear_to_srgb(std::clamp(albedo.x, 0.f, 1.f)), 0.f, 1.f) * 255));
          c[1] = uint8_t(std::lround(std::clamp(linear_to_srgb(std::clamp(albedo.y, 0.f, 1.f)), 0.f, 1.f) * 255));
          c[2] = uint8_t(std::lround(std::clamp(linear_to_srgb(std::clamp(albedo.z, 0.f, 1.f)), 0.f, 1.f) * 255));
          uint8_t* nn = r.normal.data.data() + size_t(ti) * 3;
          nn[0] = uint8_t(std::lround(std::clamp(m.x * 0.5f + 0.5f, 0.f, 1.f) * 255));
          nn[1] = uint8_t(std::lround(std::clamp(m.y * 0.5f + 0.5f, 0.f, 1.f) * 255));
          nn[2] = uint8_t(std::lround(std::clamp(m.z * 0.5f + 0.5f, 0.f, 1.f) * 255));
          if (with_height) {
            const float hv = hspan > 0 ? (height - s.height_min) / hspan : 0.5f;
            reinterpret_cast<uint16_t*>(r.height.data.data())[ti] = uint16_t(std::lround(std::clamp(hv, 0.f, 1.f) * 65535));
          }
          mask[ti] = 1;
          texel_degree[ti] = d;
          texel_error[ti] = std::abs(shown_degree - d);
        }
      },
      [&](size_t done, size_t total) { report(progress, "synthesize", double(done) / double(total)); });

  // Gutters from the nearest chart texel (bilinear filtering and mipmaps do not bleed).
  const std::vector<int32_t> src = gutter_sources(mask, W, W, options.padding);
  apply_gutter_sources(r.base_color, src);
  apply_gutter_sources(r.normal, src);
  if (with_height) apply_gutter_sources(r.height, src);
  // Texels no chart covers and no gutter reaches: the flat normal.
  for (size_t i = 0; i < src.size(); ++i)
    if (src[i] < 0) r.normal.data[i * 3] = r.normal.data[i * 3 + 1] = 128, r.normal.data[i * 3 + 2] = 255;

  double sum = 0, lo = 1, hi = 0, err = 0;
  size_t cnt = 0;
  for (size_t i = 0; i < texel_degree.size(); ++i) {
    const float d = texel_degree[i];
    if (d >= 0) sum += d, lo = std::min(lo, double(d)), hi = std::max(hi, double(d)), err += texel_error[i], ++cnt;
  }
  if (cnt == 0) throw Error("weather: no texel of the " + std::to_string(W) + "x" + std::to_string(W) + " atlas is under a chart");
  r.degree_mean = sum / double(cnt), r.degree_min = lo, r.degree_max = hi;
  r.bins_borrowed = s.bins_borrowed;
  r.texels = cnt;
  r.texel_size = texel_size;
  r.degree_error = err / double(cnt);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace texforge
