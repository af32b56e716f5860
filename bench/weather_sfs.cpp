// Shape-from-shading benchmark (bench/weather_sfs.sh): tsai-shah vs multiscale, mean angular error
// of the normal map against the true normals, light given and light estimated.
//
//   weather_sfs analytic [SIZE]        analytic height fields (exact normals, Lambertian shading)
//   weather_sfs blender DIR...         Blender Cycles scenes (layout: /work/weather-gt/README.md)
//   weather_sfs timing [SIZE]          seconds per method on a SIZE x SIZE shading, light estimated
// Environment: SFS_ITERATIONS=N (both methods' iteration count), SFS_TILT=DEG (analytic scenes'
// light tilt), SFS_AMBIENT=X (subtract X from the shading first),
// SFS_IDEAL=1 (Blender: also max(0, n.L) of the Normal pass), SFS_DEBUG=1 (the true
// shading's rho / ambient fit on stderr).
//
// Prints markdown table rows.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "io/io.hpp"
#include "weather/weather.hpp"

using namespace texforge;

namespace {

// True normals, image space (x right, y up, z out), one per pixel.
struct Scene {
  std::string name;
  int w = 0, h = 0;
  std::vector<Vec3f> normal;
  std::vector<float> mask;  // 1 = evaluated
  Vec3f light;
};

Vec3f light_from(double tilt_deg, double slant_deg) {
  if (const char* e = std::getenv("SFS_TILT")) tilt_deg = std::atof(e);  // bench experiments
  const double t = tilt_deg * std::numbers::pi / 180, s = slant_deg * std::numbers::pi / 180;
  return {float(std::cos(t) * std::sin(s)), float(std::sin(t) * std::sin(s)), float(std::cos(s))};
}

// Height field h(c, r) given with its exact slopes (dh/dc, dh/dr).
using Field = std::function<void(double c, double r, double& h, double& gc, double& gr)>;

struct Rendered {
  Scene scene;
  Image shading;
};

Rendered render(const std::string& name, int n, const Field& f, Vec3f L, bool cast_shadows, float ambient = 0.f) {
  Rendered out;
  Scene& s = out.scene;
  s.name = name, s.w = n, s.h = n, s.light = L;
  s.normal.resize(size_t(n) * n), s.mask.assign(size_t(n) * n, 1.f);
  std::vector<double> hh(size_t(n) * n);
  out.shading = make_image(n, n, 1, PixelType::f32, ColorSpace::linear);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      double h, gc, gr;
      f(c, r, h, gc, gr);
      hh[size_t(r) * n + c] = h;
      s.normal[size_t(r) * n + c] = normalized(Vec3f{float(-gc), float(gr), 1.f});
    }
  const float rho = 0.8f;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const Vec3f nn = s.normal[size_t(r) * n + c];
      float e = rho * std::max(0.f, dot(nn, L));
      if (cast_shadows && e > 0) {
        // march towards the light: (dc, dr, dh) per step = (Lx, -Ly, Lz) / |Lxy|
        const double sxy = std::hypot(L.x, L.y);
        const double dc = L.x / sxy, dr = -L.y / sxy, dz = L.z / sxy;
        double cc = c, rr = r, z = hh[size_t(r) * n + c];
        for (int k = 0; k < 2 * n; ++k) {
          cc += dc, rr += dr, z += dz;
          const int ic = int(std::lround(cc)), ir = int(std::lround(rr));
          if (ic < 0 || ir < 0 || ic >= n || ir >= n) break;
          if (hh[size_t(ir) * n + ic] > z + 0.5) { e = 0; break; }
        }
      }
      out.shading.row<float>(r)[c] = e + ambient;
    }
  return out;
}

struct Bump { double c, r, radius, height; };

Field bumps_field(int n, uint32_t seed, double neg_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  auto bumps = std::make_shared<std::vector<Bump>>();
  const int count = n * n / 900;
  for (int i = 0; i < count; ++i) {
    const double rad = 3 + 15 * U(rng) * U(rng);
    const double sign = U(rng) < neg_fraction ? -1 : 1;
    bumps->push_back({U(rng) * n, U(rng) * n, rad, sign * rad * (0.3 + 0.6 * U(rng))});
  }
  return [bumps](double c, double r, double& h, double& gc, double& gr) {
    h = gc = gr = 0;
    for (const Bump& b : *bumps) {
      const double dc = c - b.c, dr = r - b.r, s2 = b.radius * b.radius;
      const double d2 = dc * dc + dr * dr;
      if (d2 > 16 * s2) continue;
      const double e = b.height * std::exp(-d2 / (2 * s2));
      h += e, gc += -dc / s2 * e, gr += -dr / s2 * e;
    }
  };
}

struct Wave { double kc, kr, phase, amp; };

// Band-limited 1/f noise: random sinusoids, amplitude ~ wavelength (slopes equal per octave).
Field noise_field(int n, uint32_t seed, double slope) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  auto waves = std::make_shared<std::vector<Wave>>();
  for (int oct = 0; oct < 6; ++oct) {
    const double wl = 128.0 / std::pow(2.0, oct);  // 128 .. 4 px
    for (int k = 0; k < 12; ++k) {
      const double th = U(rng) * 2 * std::numbers::pi, k0 = 2 * std::numbers::pi / (wl * (0.8 + 0.4 * U(rng)));
      waves->push_back({k0 * std::cos(th), k0 * std::sin(th), U(rng) * 2 * std::numbers::pi, slope / k0 / std::sqrt(12.0)});
    }
  }
  (void)n;
  return [waves](double c, double r, double& h, double& gc, double& gr) {
    h = gc = gr = 0;
    for (const Wave& w : *waves) {
      const double a = w.kc * c + w.kr * r + w.phase;
      h += w.amp * std::sin(a);
      gc += w.amp * w.kc * std::cos(a), gr += w.amp * w.kr * std::cos(a);
    }
  };
}

// Half-buried spheres (caps 0.7 R high, steep rims: attached and cast shadows, as in the Blender
// scenes) on fine noise.
Field spheres_field(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  auto caps = std::make_shared<std::vector<Bump>>();
  for (int i = 0; i < n * n / 2500; ++i) caps->push_back({U(rng) * n, U(rng) * n, 5 + 12 * U(rng), 0});
  auto fine = noise_field(n, seed + 5, 0.12);
  return [caps, fine](double c, double r, double& h, double& gc, double& gr) {
    fine(c, r, h, gc, gr);
    double best = 0, bc = 0, br = 0;
    for (const Bump& b : *caps) {
      const double dc = c - b.c, dr = r - b.r, R2 = b.radius * b.radius, d2 = dc * dc + dr * dr;
      const double z2 = R2 - d2;
      if (z2 <= 0.09 * R2) continue;
      const double z = std::sqrt(z2), hh = z - 0.3 * b.radius;
      if (hh > best) best = hh, bc = -dc / z, br = -dr / z;
    }
    h += best, gc += bc, gr += br;
  };
}

// Sharp ridges (Lorentzian crests of sin) in a few directions plus fine noise.
Field ridges_field(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  auto waves = std::make_shared<std::vector<Wave>>();
  for (int k = 0; k < 5; ++k) {
    const double th = U(rng) * std::numbers::pi, k0 = 2 * std::numbers::pi / (20 + 50 * U(rng));
    waves->push_back({k0 * std::cos(th), k0 * std::sin(th), U(rng) * 6.28, 3 + 3 * U(rng)});
  }
  auto fine = noise_field(n, seed + 7, 0.15);
  return [waves, fine](double c, double r, double& h, double& gc, double& gr) {
    fine(c, r, h, gc, gr);
    constexpr double w2 = 0.09;  // crest width
    for (const Wave& w : *waves) {
      const double a = w.kc * c + w.kr * r + w.phase;
      const double u = std::sin(a), den = 1 + u * u / w2;
      h += w.amp / den;
      const double d = -w.amp * 2 * u * std::cos(a) / (w2 * den * den);
      gc += d * w.kc, gr += d * w.kr;
    }
  };
}

// Craters (pits with a rim) and fine noise: corrosion pitting.
Field pits_field(int n, uint32_t seed) {
  auto pits = bumps_field(n, seed, 1.0);
  auto rims = bumps_field(n, seed + 1, 0.0);
  auto fine = noise_field(n, seed + 3, 0.1);
  return [pits, rims, fine](double c, double r, double& h, double& gc, double& gr) {
    double h1, c1, r1, h2, c2, r2;
    pits(c, r, h, gc, gr);
    rims(c, r, h1, c1, r1);
    fine(c, r, h2, c2, r2);
    h += 0.5 * h1 + h2, gc += 0.5 * c1 + c2, gr += 0.5 * r1 + r2;
  };
}

double angle_deg(Vec3f a, Vec3f b) {
  const double d = std::clamp(double(dot(normalized(a), normalized(b))), -1.0, 1.0);
  return std::acos(d) * 180 / std::numbers::pi;
}

double mean_angular_error(const Scene& s, const Image& normal_map) {
  double sum = 0, wsum = 0;
  for (int r = 0; r < s.h; ++r)
    for (int c = 0; c < s.w; ++c) {
      const float m = s.mask[size_t(r) * s.w + c];
      if (m <= 0) continue;
      const uint8_t* p = normal_map.row<uint8_t>(r) + 3 * c;
      const Vec3f n{p[0] / 127.5f - 1.f, p[1] / 127.5f - 1.f, p[2] / 127.5f - 1.f};
      sum += m * angle_deg(n, s.normal[size_t(r) * s.w + c]), wsum += m;
    }
  return sum / wsum;
}

// SFS_DEBUG: rms of the true slopes along the light's tilt (a) and across it (b), and of the errors.
void slope_stats(const Scene& s, const Image& normal_map, Vec3f L) {
  const double sl = std::hypot(L.x, L.y), tx = L.x / sl, ty = L.y / sl;
  double ta = 0, tb = 0, ea = 0, eb = 0, ca = 0;
  for (int r = 0; r < s.h; ++r)
    for (int c = 0; c < s.w; ++c) {
      const uint8_t* p = normal_map.row<uint8_t>(r) + 3 * c;
      const Vec3f n{p[0] / 127.5f - 1.f, p[1] / 127.5f - 1.f, p[2] / 127.5f - 1.f}, t = s.normal[size_t(r) * s.w + c];
      const double gx = -n.x / n.z, gy = -n.y / n.z, hx = -t.x / t.z, hy = -t.y / t.z;
      const double a = tx * gx + ty * gy, b = -ty * gx + tx * gy, A = tx * hx + ty * hy, B = -ty * hx + tx * hy;
      ta += A * A, tb += B * B, ea += (a - A) * (a - A), eb += (b - B) * (b - B), ca += a * A;
    }
  const double n = double(s.w) * s.h;
  std::fprintf(stderr, "  %s: rms true a %.3f b %.3f, rms err a %.3f b %.3f, regress a_rec on a_true %.3f\n", s.name.c_str(),
               std::sqrt(ta / n), std::sqrt(tb / n), std::sqrt(ea / n), std::sqrt(eb / n), ca / ta);
}

double flat_error(const Scene& s) {
  double sum = 0, wsum = 0;
  for (size_t i = 0; i < s.normal.size(); ++i)
    if (s.mask[i] > 0) sum += s.mask[i] * angle_deg({0, 0, 1}, s.normal[i]), wsum += s.mask[i];
  return sum / wsum;
}

std::string tilt_slant(Vec3f l) {
  double t = std::atan2(l.y, l.x) * 180 / std::numbers::pi;
  if (t < 0) t += 360;
  const double sl = std::acos(std::clamp(double(l.z), -1.0, 1.0)) * 180 / std::numbers::pi;
  char b[64];
  std::snprintf(b, sizeof b, "%.0f/%.0f", t, sl);
  return b;
}

int iterations_override() {
  const char* e = std::getenv("SFS_ITERATIONS");
  return e ? std::atoi(e) : 0;
}

// SFS_DEBUG: the shading's fit E ~ rho max(0, n.L) + ambient with the true normals, percentiles.
void debug_stats(const Scene& s, const Image& shading) {
  double sd = 0, sdd = 0, se = 0, sde = 0, n = 0;
  std::vector<float> v;
  for (int r = 0; r < s.h; ++r)
    for (int c = 0; c < s.w; ++c) {
      const double d = std::max(0.f, dot(s.normal[size_t(r) * s.w + c], s.light)), e = shading.row<float>(r)[c];
      sd += d, sdd += d * d, se += e, sde += d * e, n += 1, v.push_back(float(e));
    }
  const double rho = (n * sde - sd * se) / (n * sdd - sd * sd), amb = (se - rho * sd) / n;
  std::sort(v.begin(), v.end());
  auto pct = [&](double p) { return v[size_t(p * (v.size() - 1))]; };
  std::fprintf(stderr, "%s: rho %.3f ambient %.3f mean %.3f p0.5 %.3f p5 %.3f p50 %.3f p99.5 %.3f\n", s.name.c_str(), rho, amb,
               se / n, pct(0.005), pct(0.05), pct(0.5), pct(0.995));
}

void run(const Scene& s, const Image& shading_in, const std::string& input) {
  if (std::getenv("SFS_DEBUG")) debug_stats(s, shading_in);
  Image shading = shading_in;
  if (const char* a = std::getenv("SFS_AMBIENT"))  // experiment: subtract a known ambient level
    for (int r = 0; r < shading.height; ++r)
      for (int c = 0; c < shading.width; ++c) shading.row<float>(r)[c] = std::max(0.f, shading.row<float>(r)[c] - float(std::atof(a)));
  const Vec3f est = estimate_light_direction(shading);
  const double light_err = angle_deg(est, s.light);
  const double flat = flat_error(s);
  for (int given = 1; given >= 0; --given) {
    double err[2], secs[2];
    for (int m = 0; m < 2; ++m) {
      SfsOptions o;
      o.method = m == 0 ? SfsMethod::tsai_shah : SfsMethod::multiscale;
      o.iterations = iterations_override();
      if (given) o.light = s.light;
      const SfsResult res = shape_from_shading(shading, o);
      err[m] = mean_angular_error(s, res.normal);
      if (std::getenv("SFS_DEBUG")) slope_stats(s, res.normal, given ? s.light : res.light);
      secs[m] = res.seconds;
    }
    std::printf("| %s | %dx%d | %s | %s | %.2f | %.2f | %.2f | %+.0f%% | %.2f / %.2f |\n", s.name.c_str(), s.w, s.h,
                input.c_str(), given ? ("given " + tilt_slant(s.light)).c_str()
                      : ("est. " + tilt_slant(est) + ", " + std::to_string(int(std::lround(light_err))) + " deg off").c_str(),
                flat, err[0], err[1], 100 * (err[1] - err[0]) / err[0], secs[0], secs[1]);
    std::fflush(stdout);
  }
}

void header() {
  std::printf("| scene | size | input | light tilt/slant | flat (deg) | tsai-shah (deg) | multiscale (deg) | change | seconds ts / ms |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
}

int analytic(int n) {
  header();
  struct Def { std::string name; Field f; Vec3f L; bool shadows; float ambient = 0.f; };
  const std::vector<Def> defs = {
      {"bumps", bumps_field(n, 1, 0.0), light_from(30, 45), false},
      {"bumps-shadowed", bumps_field(n, 2, 0.0), light_from(150, 55), true},
      {"noise", noise_field(n, 3, 0.35), light_from(-60, 40), false},
      {"ridges", ridges_field(n, 4), light_from(80, 50), false},
      {"pits", pits_field(n, 5), light_from(200, 45), true},
      {"spheres+ambient", spheres_field(n, 6), light_from(250, 50), true, 0.06f},
  };
  for (const Def& d : defs) {
    const Rendered r = render(d.name, n, d.f, d.L, d.shadows, d.ambient);
    run(r.scene, r.shading, "shading");
  }
  return 0;
}

Image grey_of(const Image& rgb) {
  Image g = make_image(rgb.width, rgb.height, 1, PixelType::f32, ColorSpace::linear);
  for (int r = 0; r < rgb.height; ++r)
    for (int c = 0; c < rgb.width; ++c) {
      const float* p = rgb.row<float>(r) + size_t(c) * rgb.channels;
      g.row<float>(r)[c] = rgb.channels >= 3 ? (p[0] + p[1] + p[2]) / 3.f : p[0];
    }
  return g;
}

// Seconds per method on a SIZE x SIZE shading (the 512 noise scene tiled, mirrored at the seams).
int timing(int size) {
  const Rendered r = render("noise", 512, noise_field(512, 3, 0.35), light_from(-60, 40), false);
  Image big = make_image(size, size, 1, PixelType::f32, ColorSpace::linear);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int tx = (x / 512) % 2 ? 511 - x % 512 : x % 512, ty = (y / 512) % 2 ? 511 - y % 512 : y % 512;
      big.row<float>(y)[x] = r.shading.row<float>(ty)[tx];
    }
  for (int m = 0; m < 2; ++m) {
    SfsOptions o;
    o.method = m == 0 ? SfsMethod::tsai_shah : SfsMethod::multiscale;
    const auto t0 = std::chrono::steady_clock::now();
    const SfsResult res = shape_from_shading(big, o);  // light estimated
    const double all = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("| %s | %dx%d (%.1f Mpixel) | %.2f |\n", std::string(sfs_method_name(o.method)).c_str(), size, size,
                size * double(size) / 1e6, all);
    (void)res;
  }
  return 0;
}

int blender(const std::vector<std::string>& dirs) {
  header();
  for (const std::string& dir : dirs) {
    Scene s;
    std::string d = dir;
    while (d.size() > 1 && d.back() == '/') d.pop_back();
    s.name = d.substr(d.find_last_of('/') + 1);
    std::ifstream lf(dir + "/light.json");
    if (!lf) throw Error(dir + "/light.json", "cannot open");
    const nlohmann::json lj = nlohmann::json::parse(lf);
    s.light = normalized(Vec3f{lj["direction"][0].get<float>(), lj["direction"][1].get<float>(), lj["direction"][2].get<float>()});
    const Image normal = io::read_image(dir + "/normal.exr");
    if (normal.type != PixelType::f32 || normal.channels < 3) throw Error(dir + "/normal.exr", "expected f32 RGB");
    s.w = normal.width, s.h = normal.height;
    s.normal.resize(size_t(s.w) * s.h), s.mask.assign(s.normal.size(), 1.f);
    for (int r = 0; r < s.h; ++r)
      for (int c = 0; c < s.w; ++c) {
        const float* p = normal.row<float>(r) + size_t(c) * normal.channels;
        s.normal[size_t(r) * s.w + c] = normalized(Vec3f{p[0], p[1], p[2]});  // Normal pass = image space
      }
    run(s, grey_of(io::read_image(dir + "/shading.exr")), "true shading");
    if (std::getenv("SFS_IDEAL")) {  // experiment: max(0, n.L) of the Normal pass (no ambient, shadows, noise)
      Image ideal = make_image(s.w, s.h, 1, PixelType::f32, ColorSpace::linear);
      for (int r = 0; r < s.h; ++r)
        for (int c = 0; c < s.w; ++c) ideal.row<float>(r)[c] = std::max(0.f, dot(s.normal[size_t(r) * s.w + c], s.light));
      run(s, ideal, "ideal Lambertian");
    }
    run(s, grey_of(io::read_image(dir + "/image.exr")), "photo intensity");
    // What `texforge weather sample` feeds it: the shading of decompose_intrinsic (appgen) of the photo.
    run(s, decompose_intrinsic(io::read_image(dir + "/image.png")).shading, "appgen shading (pipeline)");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "analytic";
    if (mode == "analytic") return analytic(argc > 2 ? std::atoi(argv[2]) : 512);
    if (mode == "timing") return timing(argc > 2 ? std::atoi(argv[2]) : 2048);
    if (mode == "blender") return blender(std::vector<std::string>(argv + 2, argv + argc));
    std::fprintf(stderr, "usage: weather_sfs analytic [SIZE] | blender DIR...\n");
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "weather_sfs: error: %s\n", e.what());
    return 1;
  }
}
