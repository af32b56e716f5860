// Benchmark of weathering_degree_map (weather/, the paper's chapter 5); run by
// bench/weather_degree.sh, results in bench/results_weather_degree.md.
//
//   weather_degree_bench prepare IN OUT SIZE [X Y W H]
//       IN (cropped to the W x H box at X, Y when given) resized (area filter) so its longer side
//       is SIZE, written to OUT (.jpg / .png).
//   weather_degree_bench synthetic CLEAN WEATHERED OUTDIR
//       CLEAN and WEATHERED (two photos of one material) blended through known smooth degree
//       fields (linear ramp, radial, low-frequency noise) with corrosion-like blotch noise and
//       soft thresholds; 5 seeds per class drawn (fixed RNG seed) from the field's extremes;
//       Spearman rank correlation of the recovered degree with the field (and with the blend
//       weight actually used). Writes each case's blend and colour view to OUTDIR.
//   weather_degree_bench real PHOTO SEEDS REGIONS OUT.png
//       PHOTO with hand-marked seeds (JSON) and hand-marked evaluation rectangles REGIONS (JSON
//       {"weathered": [[x0, y0, x1, y1], ...], "clean": [...]}, exclusive ends): the degree
//       distribution inside each class's rectangles and the AUC of degree as a weathered-vs-clean
//       score. Writes the colour view to OUT.png.
//   weather_degree_bench timing PHOTO SEEDS SCALE REPEATS
//       PHOTO upscaled (bicubic) by SCALE, seeds scaled alike; REPEATS runs, each timed.
// Environment (ablations): BENCH_MAX_NODES, BENCH_K, BENCH_EPSILON, BENCH_SMOOTH override DegreeOptions;
// BENCH_NOISE=SIGMA adds Gaussian noise (8-bit units) to the timing image.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/io.hpp"
#include "weather/weather.hpp"

using namespace texforge;

namespace {

cv::Mat to_mat(const Image& im) {  // RGB8 -> CV_8UC3 (RGB order kept)
  if (im.type != PixelType::u8 || im.channels < 3) throw Error("bench: expected an 8-bit RGB image");
  cv::Mat m(im.height, im.width, CV_8UC3);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      for (int c = 0; c < 3; ++c) m.at<cv::Vec3b>(y, x)[c] = im.row<uint8_t>(y)[x * im.channels + c];
  return m;
}
Image from_mat(const cv::Mat& m) {
  Image im = make_image(m.cols, m.rows, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < m.rows; ++y) std::memcpy(im.row<uint8_t>(y), m.ptr(y), size_t(m.cols) * 3);
  return im;
}

// Average ranks (ties share their mean rank).
std::vector<double> ranks(const std::vector<float>& v) {
  std::vector<uint32_t> order(v.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double mean = 0.5 * double(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) r[order[k]] = mean;
    i = j + 1;
  }
  return r;
}
double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = double(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n, mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) sab += (a[i] - ma) * (b[i] - mb), saa += (a[i] - ma) * (a[i] - ma), sbb += (b[i] - mb) * (b[i] - mb);
  return sab / std::sqrt(saa * sbb);
}
double spearman(const std::vector<float>& a, const std::vector<float>& b) { return pearson(ranks(a), ranks(b)); }

// Low-frequency value noise in [0, 1]: a coarse random grid (cells x cells) upsampled bicubically.
std::vector<float> value_noise(int w, int h, int cells, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.f, 1.f);
  cv::Mat g(cells + 3, cells + 3, CV_32F);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x) g.at<float>(y, x) = u(rng);
  cv::Mat up;
  cv::resize(g, up, cv::Size(w * (cells + 3) / cells, h * (cells + 3) / cells), 0, 0, cv::INTER_CUBIC);
  std::vector<float> out(size_t(w) * h);
  const int ox = (up.cols - w) / 2, oy = (up.rows - h) / 2;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) out[size_t(y) * w + x] = up.at<float>(y + oy, x + ox);
  return out;
}
void normalise(std::vector<float>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  const float a = *lo, b = *hi;
  for (float& x : v) x = (x - a) / (b - a);
}
float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.f, 1.f);
  return t * t * (3 - 2 * t);
}

DegreeOptions bench_options() {
  DegreeOptions o;
  if (const char* v = std::getenv("BENCH_MAX_NODES")) o.max_nodes = std::atoi(v);
  if (const char* v = std::getenv("BENCH_K")) o.k = std::atoi(v);
  if (const char* v = std::getenv("BENCH_EPSILON")) o.epsilon_factor = std::strtof(v, nullptr);
  if (const char* v = std::getenv("BENCH_SMOOTH")) o.smooth = std::strtof(v, nullptr);
  return o;
}

std::vector<float> image_floats(const Image& d) {
  const float* p = reinterpret_cast<const float*>(d.data.data());
  return std::vector<float>(p, p + size_t(d.width) * d.height);
}

int synthetic(const std::string& clean_path, const std::string& weathered_path, const std::string& outdir) {
  const Image clean = io::read_image(clean_path), weathered = io::read_image(weathered_path);
  if (clean.width != weathered.width || clean.height != weathered.height) throw Error("bench: the two photos differ in size");
  const int w = clean.width, h = clean.height;
  const size_t n = size_t(w) * h;
  std::filesystem::create_directories(outdir);
  struct Field {
    const char* name;
    std::vector<float> f;
  };
  std::mt19937 rng(20061);
  std::vector<Field> fields;
  {
    std::vector<float> f(n);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) f[size_t(y) * w + x] = float(x) / float(w - 1);
    fields.push_back({"linear ramp", f});
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float dx = float(x) - 0.5f * float(w - 1), dy = float(y) - 0.5f * float(h - 1);
        f[size_t(y) * w + x] = std::sqrt(dx * dx + dy * dy);
      }
    normalise(f);
    fields.push_back({"radial", f});
    f = value_noise(w, h, 3, rng);
    normalise(f);
    fields.push_back({"low-frequency noise", f});
  }
  // Corrosion-like perturbation: blotches (value noise, cells of 1/16 of the image) of amplitude
  // `blotch` and per-pixel Gaussian grain on the field, then a soft threshold (smoothstep from lo to
  // hi): clean below, fully weathered above. mild / soft / spotty: ever stronger blotches and
  // narrower transitions (spotty: rust spots in a clean field, mostly binary).
  struct Variant {
    const char* name;
    float blotch, grain, lo, hi;
  };
  const Variant variants[] = {
      {"mild", 0.10f, 0.03f, 0.10f, 0.90f}, {"soft", 0.20f, 0.05f, 0.15f, 0.85f}, {"spotty", 0.45f, 0.10f, 0.35f, 0.65f}};
  std::printf("| field | corrosion | Spearman(degree, field) | Spearman(degree, blend weight) | Spearman(blend weight, field) (ceiling) | nodes | edges | unreachable | seconds |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  int case_id = 0;
  for (const Field& field : fields)
    for (const Variant& v : variants) {
      std::mt19937 r(1000 + case_id);
      std::vector<float> blotch = value_noise(w, h, 16, r);
      std::normal_distribution<float> grain(0.f, 1.f);
      std::vector<float> alpha(n);
      for (size_t i = 0; i < n; ++i)
        alpha[i] = smoothstep(v.lo, v.hi, field.f[i] + v.blotch * (blotch[i] - 0.5f) * 2.f + v.grain * grain(r));
      Image blend = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
          const float a = srgb_to_linear(clean.data[i * clean.channels + c] / 255.f);
          const float b = srgb_to_linear(weathered.data[i * weathered.channels + c] / 255.f);
          blend.data[i * 3 + c] = uint8_t(std::lround(linear_to_srgb((1 - alpha[i]) * a + alpha[i] * b) * 255.f));
        }
      // Seeds: 5 pixels per class drawn from the 1% lowest / highest field values.
      std::vector<uint32_t> order(n);
      std::iota(order.begin(), order.end(), 0u);
      std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return field.f[a] < field.f[b]; });
      const size_t tail = n / 100;
      std::uniform_int_distribution<size_t> pick(0, tail - 1);
      DegreeSeeds seeds;
      for (int s = 0; s < 5; ++s) {
        const uint32_t lo = order[pick(r)], hi = order[n - 1 - pick(r)];
        seeds.clean.push_back({int(lo % w), int(lo / w)});
        seeds.weathered.push_back({int(hi % w), int(hi / w)});
      }
      const DegreeResult res = weathering_degree_map(blend, seeds, bench_options());
      const std::vector<float> degree = image_floats(res.degree);
      std::printf("| %s | %s | %.3f | %.3f | %.3f | %d | %d | %d | %.3f |\n", field.name, v.name, spearman(degree, field.f),
                  spearman(degree, alpha), spearman(alpha, field.f), res.nodes, res.edges, res.unreachable_nodes, res.seconds);
      std::fflush(stdout);
      const std::string stem = outdir + "/case" + std::to_string(case_id);
      io::write_image(blend, stem + "_blend.png");
      io::write_image(degree_color_view(res), stem + "_view.png");
      ++case_id;
    }
  return 0;
}

struct Rect {
  int x0, y0, x1, y1;
};
std::vector<Rect> rects(const nlohmann::json& doc, const char* key) {
  std::vector<Rect> out;
  for (const auto& r : doc.at(key)) out.push_back({r.at(0).get<int>(), r.at(1).get<int>(), r.at(2).get<int>(), r.at(3).get<int>()});
  return out;
}

int real(const std::string& photo_path, const std::string& seeds_path, const std::string& regions_path, const std::string& out) {
  const Image photo = io::read_image(photo_path);
  const DegreeSeeds seeds = read_degree_seeds(seeds_path);
  nlohmann::json doc = nlohmann::json::parse(std::ifstream(regions_path));
  const DegreeResult res = weathering_degree_map(photo, seeds, bench_options());
  const std::vector<float> degree = image_floats(res.degree);
  std::vector<float> in[2];  // 0 clean rectangles, 1 weathered rectangles
  for (int c = 0; c < 2; ++c)
    for (const Rect& r : rects(doc, c ? "weathered" : "clean"))
      for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x) in[c].push_back(degree[size_t(y) * photo.width + x]);
  // AUC (Mann-Whitney, ties count half) of degree as a weathered score.
  std::vector<float> all = in[0];
  all.insert(all.end(), in[1].begin(), in[1].end());
  const std::vector<double> rk = ranks(all);
  double sum1 = 0;
  for (size_t i = in[0].size(); i < all.size(); ++i) sum1 += rk[i];
  const double n0 = double(in[0].size()), n1 = double(in[1].size());
  const double auc = (sum1 - n1 * (n1 + 1) / 2) / (n0 * n1);
  std::printf("photo %dx%d, %zu weathered + %zu clean seeds: %d nodes, %d edges, %d unreachable, %.3f s\n", photo.width,
              photo.height, seeds.weathered.size(), seeds.clean.size(), res.nodes, res.edges, res.unreachable_nodes, res.seconds);
  std::printf("| region | pixels | mean | p10 | median | p90 | share > 0.5 |\n|---|---|---|---|---|---|---|\n");
  for (int c = 1; c >= 0; --c) {
    std::vector<float> v = in[c];
    std::sort(v.begin(), v.end());
    auto q = [&](double p) { return v[std::min(v.size() - 1, size_t(p * double(v.size())))]; };
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
    const double above = double(std::count_if(v.begin(), v.end(), [](float d) { return d > 0.5f; })) / double(v.size());
    std::printf("| hand-marked %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f |\n", c ? "weathered" : "clean", v.size(), mean, q(0.1),
                q(0.5), q(0.9), above);
  }
  size_t cls[3] = {0, 0, 0};
  for (uint8_t s : res.seed_class.data) ++cls[s];
  std::printf("AUC (degree as a weathered-vs-clean score over the marked rectangles): %.4f\n", auc);
  std::printf("expanded sets: X1 %.1f%% of pixels, X0 %.1f%%, graded %.1f%%\n", 100.0 * cls[2] / degree.size(),
              100.0 * cls[1] / degree.size(), 100.0 * cls[0] / degree.size());
  io::write_image(degree_color_view(res), out);
  return 0;
}

int timing(const std::string& photo_path, const std::string& seeds_path, int scale, int repeats) {
  const Image photo = io::read_image(photo_path);
  cv::Mat up;
  cv::resize(to_mat(photo), up, cv::Size(photo.width * scale, photo.height * scale), 0, 0, cv::INTER_CUBIC);
  Image big = from_mat(up);
  if (const char* v = std::getenv("BENCH_NOISE")) {  // sensor-like noise: many more distinct colours
    std::mt19937 rng(5);
    std::normal_distribution<float> g(0.f, std::strtof(v, nullptr));
    for (uint8_t& c : big.data) c = uint8_t(std::clamp(float(c) + g(rng), 0.f, 255.f));
  }
  DegreeSeeds seeds = read_degree_seeds(seeds_path);
  for (auto* list : {&seeds.weathered, &seeds.clean})
    for (Pixel& p : *list) p = {p.x * scale + scale / 2, p.y * scale + scale / 2};
  std::printf("%dx%d (%.2f MP)\n", big.width, big.height, double(big.width) * big.height / 1e6);
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const DegreeResult res = weathering_degree_map(big, seeds, bench_options());
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("run %d: %.3f s (DegreeResult::seconds %.3f), %d nodes, %d edges, %d unreachable\n", i + 1, wall, res.seconds,
                res.nodes, res.edges, res.unreachable_nodes);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "prepare" && (argc == 5 || argc == 9)) {
      const Image in = io::read_image(argv[2]);
      const int size = std::stoi(argv[4]);
      cv::Mat src = to_mat(in);
      if (argc == 9) src = src(cv::Rect(std::stoi(argv[5]), std::stoi(argv[6]), std::stoi(argv[7]), std::stoi(argv[8]))).clone();
      const double s = double(size) / std::max(src.cols, src.rows);
      cv::Mat out;
      cv::resize(src, out, cv::Size(int(std::lround(src.cols * s)), int(std::lround(src.rows * s))), 0, 0, cv::INTER_AREA);
      io::write_image(from_mat(out), argv[3]);
      return 0;
    }
    if (cmd == "synthetic" && argc == 5) return synthetic(argv[2], argv[3], argv[4]);
    if (cmd == "real" && argc == 6) return real(argv[2], argv[3], argv[4], argv[5]);
    if (cmd == "timing" && argc == 6) return timing(argv[2], argv[3], std::stoi(argv[4]), std::stoi(argv[5]));
    std::fprintf(stderr, "usage: see the comment at the top of bench/weather_degree.cpp\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "weather_degree_bench: %s\n", e.what());
    return 1;
  }
}
