// texforge weather sample PHOTO -o DIR: one photo of a weathered material -> albedo, shading,
//   height, normal and weathering degree maps (pipeline/weather_sample).
// texforge weather apply MESH --sample DIR -o OUT: a mesh + per-vertex degrees -> a weathered
//   asset with base colour and normal maps (pipeline/weather_asset).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "pipeline/pipeline.hpp"

namespace texforge::cli {

namespace fs = std::filesystem;

namespace {

// f32 linear RGB -> RGB8 sRGB.
Image srgb8(const Image& linear) {
  Image out = make_image(linear.width, linear.height, linear.channels, PixelType::u8, ColorSpace::srgb);
  const float* src = reinterpret_cast<const float*>(linear.data.data());
  for (size_t i = 0; i < out.data.size(); ++i)
    out.data[i] = uint8_t(std::lround(linear_to_srgb(std::clamp(std::isfinite(src[i]) ? src[i] : 0.f, 0.f, 1.f)) * 255));
  return out;
}

// f32 grey -> 16-bit grey over [lo, hi] (lo = hi: mid grey).
Image grey16(const Image& f, float lo, float hi) {
  Image out = make_image(f.width, f.height, 1, PixelType::u16, ColorSpace::linear);
  const float* src = reinterpret_cast<const float*>(f.data.data());
  uint16_t* dst = reinterpret_cast<uint16_t*>(out.data.data());
  for (size_t i = 0; i < size_t(f.width) * size_t(f.height); ++i) {
    const float v = src[size_t(f.channels) * i];
    const float t = hi > lo ? (v - lo) / (hi - lo) : 0.5f;
    dst[i] = uint16_t(std::lround(std::clamp(std::isfinite(t) ? t : 0.f, 0.f, 1.f) * 65535));
  }
  return out;
}

std::pair<float, float> range_of(const Image& f) {
  const float* src = reinterpret_cast<const float*>(f.data.data());
  const size_t n = size_t(f.width) * size_t(f.height) * size_t(f.channels);
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < n; ++i)
    if (std::isfinite(src[i])) lo = std::min(lo, src[i]), hi = std::max(hi, src[i]);
  if (lo > hi) lo = hi = 0;
  return {lo, hi};
}

nlohmann::ordered_json times_json(const std::vector<CaptureStage>& times) {
  nlohmann::ordered_json secs = nlohmann::ordered_json::object();
  double total = 0;
  for (const CaptureStage& s : times) secs[s.stage] = s.seconds, total += s.seconds;
  secs["total"] = total;
  return secs;
}

void write_all(const std::vector<std::pair<std::string, std::vector<uint8_t>>>& files) {
  for (const auto& [path, bytes] : files) write_file_atomic(path, bytes.data(), bytes.size());
}

Run add_sample(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string photo, output, seeds, strokes, intrinsic = "appgen", sfs = "multiscale", light, report;
    WeatherSampleOptions w;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("photo", o->photo, "Photo of a weathered material, seen head on (PNG, JPEG, TIFF, BMP, EXR)")->required();
  app.add_option("-o,--output", o->output,
                 "Output folder: albedo.png, shading.png, normal.png, height.png, degree.png, degree_view.png, sample.json")
      ->required();
  app.add_option("--seeds", o->seeds,
                 "Most / least weathered pixels: JSON {\"weathered\": [[x,y],...], \"clean\": [[x,y],...]} or a PNG "
                 "scribble (red = weathered, green = clean). Without it: no degree map");
  app.add_option("--strokes", o->strokes, "appgen: PNG mask of regions that break the local-albedo assumption (non-zero = stroke)");
  app.add_option("--intrinsic", o->intrinsic, "Albedo / shading separation: appgen (default) or retinex")
      ->check(CLI::IsMember({"appgen", "retinex"}))
      ->capture_default_str();
  app.add_option("--window", o->w.intrinsic.window, "appgen: local window W (pixels)")->check(CLI::Range(3, 512))->capture_default_str();
  app.add_option("--sfs", o->sfs, "Shape from shading: multiscale (default) or tsai-shah (the paper's baseline)")
      ->check(CLI::IsMember({"multiscale", "tsai-shah"}))
      ->capture_default_str();
  app.add_option("--light", o->light, "Light direction X,Y,Z in the image (x right, y up, z towards the viewer); default: estimated");
  app.add_option("--strength", o->w.sfs.strength, "Normal map strength (slope scale)")->check(CLI::Range(0.01, 100.0))->capture_default_str();
  app.add_option("--k", o->w.degree.k, "Degree map: neighbours per node (k-rule)")->check(CLI::Range(2, 64))->capture_default_str();
  o->w.degree.smooth = -1;
  app.add_option("--degree-smooth", o->w.degree.smooth,
                 "Degree map: Gaussian sigma in pixels (0 = per pixel, the paper's; -1 = auto, the photo's short side / 64)")
      ->check(CLI::Range(-1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--max-nodes", o->w.degree.max_nodes, "Degree map: appearance-space nodes (quantisation)")
      ->check(CLI::Range(64, 1 << 22))
      ->capture_default_str();
  app.add_option("--report", o->report, "Also write the JSON report to this file (it is always in OUT/sample.json)");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");
  return [o, &g]() {
    WeatherSampleOptions w = o->w;
    w.intrinsic.method = *parse_intrinsic_method(o->intrinsic);
    w.sfs.method = *parse_sfs_method(o->sfs);
    if (!o->light.empty()) {
      const Vec3f l = parse_direction(o->light, "--light");
      if (!(l.z > 0)) throw UsageError("--light " + o->light + ": the light must come from the viewer's side (z > 0)");
      w.sfs.light = l;
    }
    if (fs::exists(o->output) && !fs::is_directory(o->output)) throw Error(o->output, "exists and is not a folder");
    const Image photo = io::read_image(o->photo);
    Image strokes;
    if (!o->strokes.empty()) strokes = io::read_image(o->strokes), w.intrinsic.strokes = &strokes;
    std::optional<DegreeSeeds> seeds;
    if (!o->seeds.empty()) seeds = read_degree_seeds(o->seeds);

    WeatherSampleResult r;
    try {
      r = weather_sample(photo, seeds ? &*seeds : nullptr, w, progress_bar(g));
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(seeds && e.message().find("seed") != std::string::npos ? o->seeds : o->photo, e.message());
    }

    const fs::path dir(o->output);
    std::vector<std::pair<std::string, std::vector<uint8_t>>> files;
    auto png = [&](const char* name, const Image& im) { files.emplace_back((dir / name).string(), io::encode_image(im, ".png")); };
    png("albedo.png", srgb8(r.intrinsic.albedo));
    const auto [slo, shi] = range_of(r.intrinsic.shading);
    png("shading.png", grey16(r.intrinsic.shading, 0.f, std::max(shi, 1e-6f)));
    png("normal.png", r.shape.normal);
    const auto [hlo, hhi] = range_of(r.shape.height);
    png("height.png", grey16(r.shape.height, hlo, hhi));
    if (seeds) {
      png("degree.png", grey16(r.degree.degree, 0.f, 1.f));
      png("degree_view.png", degree_color_view(r.degree));
    }
    nlohmann::ordered_json j;
    j["photo"] = o->photo;
    j["output"] = o->output;
    j["size"] = {photo.width, photo.height};
    j["intrinsic"] = {{"method", o->intrinsic}, {"window", w.intrinsic.window}, {"shading_max", shi}, {"shading_min", slo}};
    j["shape_from_shading"] = {{"method", o->sfs},
                               {"light", {r.shape.light.x, r.shape.light.y, r.shape.light.z}},
                               {"light_estimated", !w.sfs.light.has_value()},
                               {"height_range", {hlo, hhi}},
                               {"strength", w.sfs.strength}};
    if (seeds) {
      j["degree"] = {{"seeds_weathered", seeds->weathered.size()},
                     {"seeds_clean", seeds->clean.size()},
                     {"nodes", r.degree.nodes},
                     {"edges", r.degree.edges},
                     {"unreachable_nodes", r.degree.unreachable_nodes},
                     {"k", w.degree.k},
                     {"smooth", w.degree.smooth < 0 ? std::min(photo.width, photo.height) / 64.0 : double(w.degree.smooth)}};
    } else {
      j["degree"] = nullptr;
    }
    j["seconds"] = times_json(r.times);
    const std::string text = j.dump(1) + "\n";
    files.emplace_back((dir / "sample.json").string(), std::vector<uint8_t>(text.begin(), text.end()));
    fs::create_directories(dir);
    write_all(files);
    if (!o->report.empty()) write_file_atomic(o->report, text.data(), text.size());
    if (o->json) std::printf("%s\n", j.dump(1).c_str());
    else if (!g.quiet)
      std::fprintf(stderr, "wrote %s: %dx%d sample, %s albedo, %s normals (light %.2f,%.2f,%.2f)%s, %.1f s\n", o->output.c_str(),
                   photo.width, photo.height, o->intrinsic.c_str(), o->sfs.c_str(), r.shape.light.x, r.shape.light.y,
                   r.shape.light.z, seeds ? ", degree map" : ", no degree map (no --seeds)", double(j["seconds"]["total"]));
    return 0;
  };
}

Run add_apply(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    bool web = false;  // --web (apps/optimize.cpp)
    std::string mesh, sample, output, degree = "radial", maps, report;
    WeatherAssetOptions w;
    double scale = 0;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  add_web_flag(app, o->web);
  app.add_option("mesh", o->mesh, "The mesh to weather (any format texforge reads)")->required();
  app.add_option("--sample", o->sample, "A sample folder from `texforge weather sample`")->required();
  app.add_option("-o,--output", o->output, "The weathered asset (.glb recommended; .gltf, .obj with .mtl)")->required();
  app.add_option("--degree", o->degree,
                 "Per-vertex weathering degree: radial[:CX,CY,CZ[,R]] (0 at the centre, 1 at R), axis:[-]x|y|z, "
                 "vertex-colors, texture:PATH (grey at the mesh's UVs) or values:PATH (one number per vertex per line)")
      ->capture_default_str();
  app.add_option("--texture-size", o->w.synthesis.texture_size, "Width and height of the maps")
      ->check(CLI::Range(16, 16384))
      ->capture_default_str();
  app.add_option("--scale", o->scale, "World units one sample pixel covers (default: the sample spans 1/4 of the mesh's diagonal)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", o->w.synthesis.seed, "Random seed of the patch layout")->capture_default_str();
  app.add_flag("--keep-uv", o->w.keep_uv, "Synthesize on the mesh's own atlas (it must not overlap itself) instead of a new one");
  app.add_option("--maps", o->maps, "Also write base_color.png, normal.png (and height.png) into this folder");
  app.add_option("--report", o->report, "Write the JSON report to this file");
  app.add_flag("--json", o->json, "Print the JSON report on stdout");
  return [o, &g]() {
    DegreeRule rule;
    try {  // only the text of the option is parsed here (a values: file is read later): a usage error
      rule = parse_degree_rule(o->degree, "--degree");
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
    io::ReadReport rr;
    const Mesh mesh = io::read_mesh(o->mesh, &rr);
    if (mesh.triangles.empty()) throw Error(o->mesh, mesh.positions.empty() ? "mesh is empty" : "has no faces");
    for (const std::string& w : rr.warnings) print_warning(w);
    std::vector<float> degrees;
    try {
      degrees = vertex_degrees(mesh, rule);
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(o->mesh, e.message());
    }
    WeatherSample sample = read_weather_sample(o->sample);
    sample.texel_size = o->scale;
    const bool has_degree = fs::exists(fs::path(o->sample) / "degree.png");
    if (!has_degree)
      print_warning(o->sample + ": no degree.png (sampled without --seeds): every texel is drawn from the whole sample");

    WeatherAssetResult r;
    try {
      r = weather_asset(mesh, degrees, sample, o->w, progress_bar(g));
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(e.message().find("sample") != std::string::npos ? o->sample : o->mesh, e.message());
    }
    if (r.maps.bins_borrowed > 0 && has_degree)
      print_warning(o->sample + ": " + std::to_string(r.maps.bins_borrowed) + " of 8 degree ranges have no texels in the sample; "
                    "their texels come from the nearest range");

    nlohmann::ordered_json j;
    j["mesh"] = o->mesh;
    j["sample"] = o->sample;
    j["output"] = o->output;
    j["degree_rule"] = o->degree;
    j["faces"] = r.mesh.triangles.size();
    j["charts"] = r.charts;
    j["texture_size"] = o->w.synthesis.texture_size;
    j["texel_size"] = r.maps.texel_size;
    j["texels"] = r.maps.texels;
    j["degree"] = {{"min", r.maps.degree_min}, {"mean", r.maps.degree_mean}, {"max", r.maps.degree_max}};
    j["bins_borrowed"] = r.maps.bins_borrowed;
    j["degree_error"] = r.maps.degree_error;
    j["seconds"] = times_json(r.times);

    std::vector<std::pair<std::string, std::vector<uint8_t>>> files;
    if (!o->maps.empty()) {
      const fs::path dir(o->maps);
      files.emplace_back((dir / "base_color.png").string(), io::encode_image(r.maps.base_color, ".png"));
      files.emplace_back((dir / "normal.png").string(), io::encode_image(r.maps.normal, ".png"));
      if (!r.maps.height.empty()) files.emplace_back((dir / "height.png").string(), io::encode_image(r.maps.height, ".png"));
    }
    io::WriteReport wr;
    write_output_mesh(r.mesh, o->output, {}, &wr, o->web);
    for (const std::string& w : wr.warnings) print_warning(w);
    if (!o->maps.empty()) fs::create_directories(o->maps);  // after the mesh: a failed write leaves no folder
    write_all(files);
    const std::string text = j.dump(1) + "\n";
    if (!o->report.empty()) write_file_atomic(o->report, text.data(), text.size());
    if (o->json) std::printf("%s\n", j.dump(1).c_str());
    else if (!g.quiet)
      std::fprintf(stderr, "wrote %s: %zu faces, %u charts, %dx%d maps, degree %.2f..%.2f (mean %.2f), %.1f s\n", o->output.c_str(),
                   r.mesh.triangles.size(), r.charts, o->w.synthesis.texture_size, o->w.synthesis.texture_size,
                   r.maps.degree_min, r.maps.degree_max, r.maps.degree_mean, double(j["seconds"]["total"]));
    return 0;
  };
}

}  // namespace

Run add_weather(CLI::App& app, const GlobalOptions& g) {
  app.require_subcommand(1);
  app.fallthrough();  // -q / --threads of `weather` may follow the verb
  CLI::App* sample = app.add_subcommand("sample", "One photo of a weathered material -> albedo, shading, height, normal and degree maps");
  CLI::App* apply = app.add_subcommand("apply", "A mesh + per-vertex degrees + a sample -> weathered GLB (base colour + normal map)");
  Run run_sample = add_sample(*sample, g);
  Run run_apply = add_apply(*apply, g);
  return [sample, run_sample, run_apply]() { return sample->parsed() ? run_sample() : run_apply(); };
}

}  // namespace texforge::cli
