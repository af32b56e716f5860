// weather_intrinsic: weather/'s intrinsic decomposition (appgen, retinex) and two trivial
// baselines scored against ground truth (bench/weather_intrinsic.sh).
//
//   weather_intrinsic GT_DIR [SCENE ...] [--out DIR] [--window W] [--iterations N] [--no-clean]
//   weather_intrinsic --time PHOTO K    time both methods on PHOTO tiled K x K (mirrored), no scores
//
// GT_DIR/<scene>/ as bench/weather/make_intrinsic_scenes.py writes it: image.png (the photo, sRGB
// 8-bit), albedo.exr (true albedo, linear RGB), shading.exr (true shading, linear grey). Scenes:
// the given names, or every folder of GT_DIR that has an image.png.
// Methods: appgen and retinex (decompose_intrinsic, default options but for the flags), and
//   image-albedo    albedo = the linear photo, shading = 1
//   const-albedo    albedo = 1, shading = the photo's intensity (r + g + b) / 3
// Metrics (both scale-invariant: every estimate is only known up to a factor):
//   LMSE    local MSE of Grosse et al. 2009 (their intrinsic.py's local_error): on every 20 x 20
//           window at a step of 10, the squared error after the best scale factor for that window,
//           summed, divided by the sum of the truth squared over the same windows. Albedo: the
//           three channels together (one factor per window).
//   siMSE   mean squared error after the one best global factor (MPI-Sintel's "MSE").
// Prints a markdown table per scene, then the mean over the scenes; --out DIR writes each method's
// albedo and shading as sRGB 8-bit PNGs (shading / its 99th percentile) for viewing.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/io.hpp"
#include "weather/weather.hpp"

using namespace texforge;
namespace fs = std::filesystem;

namespace {

struct Plane {  // float image, c channels interleaved
  int w = 0, h = 0, c = 0;
  std::vector<double> v;
};

Plane to_plane(const Image& im, int want_channels) {
  Plane p{im.width, im.height, want_channels, {}};
  p.v.resize(size_t(p.w) * p.h * want_channels);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      for (int k = 0; k < want_channels; ++k) {
        const int src = std::min(k, im.channels >= 3 ? 2 : 0);
        const size_t at = size_t(x) * im.channels + src;
        double f = 0;
        if (im.type == PixelType::f32) f = im.row<float>(y)[at];
        else if (im.type == PixelType::u16) f = im.row<uint16_t>(y)[at] / 65535.0;
        else f = im.row<uint8_t>(y)[at] / 255.0;
        if (im.type != PixelType::f32 && im.color_space == ColorSpace::srgb) f = srgb_to_linear(float(f));
        p.v[(size_t(y) * p.w + x) * want_channels + k] = f;
      }
  return p;
}

double lmse(const Plane& truth, const Plane& est, int window = 20, int step = 10) {
  double ssq = 0, total = 0;
  const int c = truth.c;
  for (int y0 = 0; y0 + window <= truth.h; y0 += step)
    for (int x0 = 0; x0 + window <= truth.w; x0 += step) {
      double te = 0, ee = 0, tt = 0;
      for (int y = y0; y < y0 + window; ++y)
        for (int x = x0; x < x0 + window; ++x)
          for (int k = 0; k < c; ++k) {
            const size_t i = (size_t(y) * truth.w + x) * c + k;
            te += truth.v[i] * est.v[i], ee += est.v[i] * est.v[i], tt += truth.v[i] * truth.v[i];
          }
      const double a = ee > 1e-12 ? te / ee : 0.0;
      // sum (t - a e)^2 = tt - 2 a te + a^2 ee
      ssq += std::max(0.0, tt - 2 * a * te + a * a * ee);
      total += tt;
    }
  return total > 0 ? ssq / total : 0.0;
}

double si_mse(const Plane& truth, const Plane& est) {
  double te = 0, ee = 0;
  for (size_t i = 0; i < truth.v.size(); ++i) te += truth.v[i] * est.v[i], ee += est.v[i] * est.v[i];
  const double a = ee > 0 ? te / ee : 0.0;
  double s = 0;
  for (size_t i = 0; i < truth.v.size(); ++i) s += (truth.v[i] - a * est.v[i]) * (truth.v[i] - a * est.v[i]);
  return s / double(truth.v.size());
}

void write_view(const Plane& p, const std::string& path) {
  std::vector<double> s = p.v;
  std::nth_element(s.begin(), s.begin() + size_t(0.99 * double(s.size() - 1)), s.end());
  const double top = std::max(1e-12, s[size_t(0.99 * double(s.size() - 1))]);
  const bool norm = p.c == 1;
  Image im = make_image(p.w, p.h, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < size_t(p.w) * p.h; ++i)
    for (int k = 0; k < 3; ++k) {
      double f = p.v[i * p.c + std::min(k, p.c - 1)];
      if (norm) f /= top;
      im.data[i * 3 + k] = uint8_t(std::lround(255.0 * linear_to_srgb(float(std::clamp(f, 0.0, 1.0)))));
    }
  io::write_image(im, path);
}

struct Row {
  std::string method;
  double lmse_a = 0, lmse_s = 0, mse_a = 0, mse_s = 0, seconds = 0;
};

}  // namespace

// PHOTO mirrored K x K times (a multi-megapixel photo with the statistics of a real one).
Image tiled(const Image& im, int k) {
  Image out = make_image(im.width * k, im.height * k, im.channels, im.type, im.color_space);
  const size_t px = size_t(im.channels) * bytes_per_channel(im.type);
  for (int y = 0; y < out.height; ++y) {
    const int ty = y / im.height, sy = ty % 2 ? im.height - 1 - y % im.height : y % im.height;
    for (int x = 0; x < out.width; ++x) {
      const int tx = x / im.width, sx = tx % 2 ? im.width - 1 - x % im.width : x % im.width;
      std::memcpy(out.row<uint8_t>(y) + size_t(x) * px, im.row<uint8_t>(sy) + size_t(sx) * px, px);
    }
  }
  return out;
}

int time_methods(const std::string& path, int k) {
  const Image photo = tiled(io::read_image(path), k);
  for (IntrinsicMethod m : {IntrinsicMethod::appgen, IntrinsicMethod::retinex}) {
    IntrinsicOptions o;
    o.method = m;
    for (int run = 0; run < 2; ++run) {
      const IntrinsicResult r = decompose_intrinsic(photo, o);
      std::printf("%s %dx%d (%.1f MP) run %d: %.2f s\n", std::string(intrinsic_method_name(m)).c_str(), photo.width,
                  photo.height, photo.width * double(photo.height) / 1e6, run + 1, r.seconds);
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "--time") == 0) return time_methods(argv[2], std::atoi(argv[3]));
  std::string gt_dir, out_dir;
  std::vector<std::string> scenes;
  IntrinsicOptions base;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out_dir = argv[++i];
    else if (a == "--window" && i + 1 < argc) base.window = std::stoi(argv[++i]);
    else if (a == "--iterations" && i + 1 < argc) base.iterations = std::stoi(argv[++i]);
    else if (a == "--no-clean") base.clean_highlights = false;
    else if (gt_dir.empty()) gt_dir = a;
    else scenes.push_back(a);
  }
  if (gt_dir.empty()) {
    std::fprintf(stderr, "usage: weather_intrinsic GT_DIR [SCENE ...] [--out DIR] [--window W] [--iterations N] [--no-clean]\n");
    return 2;
  }
  if (scenes.empty()) {
    for (const auto& e : fs::directory_iterator(gt_dir))
      if (fs::exists(e.path() / "image.png")) scenes.push_back(e.path().filename().string());
    std::sort(scenes.begin(), scenes.end());
  }
  std::map<std::string, std::vector<double>> sums;
  std::vector<std::string> order;
  try {
    for (const std::string& sc : scenes) {
      const fs::path d = fs::path(gt_dir) / sc;
      const Image photo = io::read_image((d / "image.png").string());
      const Plane ta = to_plane(io::read_image((d / "albedo.exr").string()), 3);
      const Plane ts = to_plane(io::read_image((d / "shading.exr").string()), 1);
      const Plane lin = to_plane(photo, 3);
      std::vector<Row> rows;
      auto score = [&](const std::string& name, const Plane& a, const Plane& s, double seconds) {
        rows.push_back({name, lmse(ta, a), lmse(ts, s), si_mse(ta, a), si_mse(ts, s), seconds});
        if (!out_dir.empty()) {
          fs::create_directories(fs::path(out_dir) / sc);
          write_view(a, (fs::path(out_dir) / sc / (name + "_albedo.png")).string());
          write_view(s, (fs::path(out_dir) / sc / (name + "_shading.png")).string());
        }
      };
      for (IntrinsicMethod m : {IntrinsicMethod::appgen, IntrinsicMethod::retinex}) {
        IntrinsicOptions o = base;
        o.method = m;
        const IntrinsicResult r = decompose_intrinsic(photo, o);
        score(std::string(intrinsic_method_name(m)), to_plane(r.albedo, 3), to_plane(r.shading, 1), r.seconds);
      }
      {
        Plane ones{lin.w, lin.h, 1, std::vector<double>(size_t(lin.w) * lin.h, 1.0)};
        score("image-albedo", lin, ones, 0);
      }
      {
        Plane ones{lin.w, lin.h, 3, std::vector<double>(size_t(lin.w) * lin.h * 3, 1.0)};
        Plane inten{lin.w, lin.h, 1, std::vector<double>(size_t(lin.w) * lin.h)};
        for (size_t i = 0; i < inten.v.size(); ++i) inten.v[i] = (lin.v[i * 3] + lin.v[i * 3 + 1] + lin.v[i * 3 + 2]) / 3;
        score("const-albedo", ones, inten, 0);
      }
      std::printf("\n### %s (%dx%d)\n\n", sc.c_str(), lin.w, lin.h);
      std::printf("| method | LMSE albedo | LMSE shading | LMSE mean | siMSE albedo | siMSE shading | seconds |\n");
      std::printf("|---|---|---|---|---|---|---|\n");
      for (const Row& r : rows) {
        std::printf("| %s | %.4f | %.4f | %.4f | %.5f | %.5f | %.3f |\n", r.method.c_str(), r.lmse_a, r.lmse_s,
                    0.5 * (r.lmse_a + r.lmse_s), r.mse_a, r.mse_s, r.seconds);
        auto& s = sums[r.method];
        if (s.empty()) s.assign(6, 0.0), order.push_back(r.method);
        s[0] += r.lmse_a, s[1] += r.lmse_s, s[2] += 0.5 * (r.lmse_a + r.lmse_s), s[3] += r.mse_a, s[4] += r.mse_s,
            s[5] += r.seconds;
      }
      std::fflush(stdout);
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "weather_intrinsic: %s\n", e.what());
    return 1;
  }
  std::printf("\n### mean over %zu scenes\n\n", scenes.size());
  std::printf("| method | LMSE albedo | LMSE shading | LMSE mean | siMSE albedo | siMSE shading | seconds |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  const double n = double(scenes.size());
  for (const std::string& m : order) {
    const auto& s = sums[m];
    std::printf("| %s | %.4f | %.4f | %.4f | %.5f | %.5f | %.3f |\n", m.c_str(), s[0] / n, s[1] / n, s[2] / n, s[3] / n,
                s[4] / n, s[5] / n);
  }
  return 0;
}
