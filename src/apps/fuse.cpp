// texforge fuse DIFFUSE RELIEF_OR_NORMAL -o OUT: a colour texture that also shows the relief
// (Verhoeven et al. 2017): the normal map decolorized into a relief image, its contrast enhanced,
// and fused with the diffuse texture in linear light; chart-aware with --charts-from MESH.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "core/tangents.hpp"
#include "fuse/fuse.hpp"
#include "io/io.hpp"
#include "raster/texels.hpp"

namespace texforge::cli {

namespace {

template <typename T>
std::string names_of(const std::vector<T>& names) {
  std::string s;
  for (std::string_view n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

// The diffuse texture as 8-bit sRGB: 16-bit files rounded, float (linear, EXR) encoded.
Image diffuse_u8(const Image& in, const std::string& path) {
  if (in.channels < 3) throw Error(path, "the diffuse texture must be RGB or RGBA (it has " + std::to_string(in.channels) + " channel(s))");
  if (in.type == PixelType::u8) return in;
  Image out = make_image(in.width, in.height, in.channels, PixelType::u8, ColorSpace::srgb);
  const size_t n = size_t(in.width) * in.height * in.channels;
  for (size_t i = 0; i < n; ++i) {
    float v;
    if (in.type == PixelType::u16) {
      v = float(reinterpret_cast<const uint16_t*>(in.data.data())[i]) / 65535.f;
    } else {
      v = std::clamp(reinterpret_cast<const float*>(in.data.data())[i], 0.f, 1.f);
      if (!(v == v)) v = 0.f;
      if (i % size_t(in.channels) < 3) v = linear_to_srgb(v);  // alpha stays linear
    }
    out.data[i] = uint8_t(std::lround(v * 255.f));
  }
  return out;
}

// A relief image given directly: grey (or RGB, as Rec.709 luma) in [0, 1].
Image relief_f32(const Image& in) {
  Image out = make_image(in.width, in.height, 1, PixelType::f32, ColorSpace::linear);
  const int c = in.channels;
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x) {
      float v[3];
      for (int k = 0; k < 3; ++k) {
        const int ch = c >= 3 ? k : 0;
        if (in.type == PixelType::u8) v[k] = float(in.row<uint8_t>(y)[x * c + ch]) / 255.f;
        else if (in.type == PixelType::u16) v[k] = float(in.row<uint16_t>(y)[x * c + ch]) / 65535.f;
        else v[k] = in.row<float>(y)[x * c + ch];
      }
      const float g = c >= 3 ? 0.2126f * v[0] + 0.7152f * v[1] + 0.0722f * v[2] : v[0];
      out.row<float>(y)[x] = g == g ? std::clamp(g, 0.f, 1.f) : 0.5f;
    }
  return out;
}

Image relief_u16(const Image& relief) {
  Image out = make_image(relief.width, relief.height, 1, PixelType::u16, ColorSpace::linear);
  for (int y = 0; y < relief.height; ++y)
    for (int x = 0; x < relief.width; ++x)
      out.row<uint16_t>(y)[x] = uint16_t(std::lround(std::clamp(relief.row<float>(y)[x], 0.f, 1.f) * 65535.f));
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Run add_fuse(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string diffuse, second, output, input = "normal", decolor = "raking", mode = std::string(fuse_mode_name(FuseOptions{}.mode)), charts_from, save_relief, light, report;
    float contrast = ContrastOptions{}.amount, base_opacity = FuseOptions{}.base_opacity, top_opacity = FuseOptions{}.top_opacity;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("DIFFUSE", o->diffuse, "Colour (diffuse) texture, RGB or RGBA")->required();
  app.add_option("RELIEF_OR_NORMAL", o->second, "Tangent-space normal map (+Y, glTF), or a grey relief with --input relief")
      ->required();
  app.add_option("-o,--output", o->output, "Output texture (8-bit sRGB; .png .jpg .tga .bmp .tiff)")->required();
  app.add_option("--input", o->input, "What RELIEF_OR_NORMAL is: normal or relief")->capture_default_str();
  CLI::Option* decolor =
      app.add_option("--decolor", o->decolor,
                     "Normal map -> relief: " + names_of(decolor_method_names()) + " (raking needs --charts-from; without it the default is relief)")
          ->capture_default_str();
  app.add_option("--light", o->light, "raking: world direction X,Y,Z the relief is lit from (default 0,1,0.5: above, front)");
  CLI::Option* contrast = app.add_option("--contrast", o->contrast,
                                         "CLAHE amount in [0, 1] after levels (with --input relief: none unless given)")
                              ->capture_default_str();
  app.add_option("--mode", o->mode, "Fusion: " + names_of(fuse_mode_names()))->capture_default_str();
  app.add_option("--base-opacity", o->base_opacity, "Diffuse layer opacity over mid grey, [0, 1]")->capture_default_str();
  app.add_option("--top-opacity", o->top_opacity, "Relief layer opacity, [0, 1]")->capture_default_str();
  app.add_option("--charts-from", o->charts_from, "Mesh with the texture's UVs: filters stay inside each chart");
  app.add_option("--save-relief", o->save_relief, "Also write the enhanced relief (16-bit grey PNG)");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print a JSON report on stdout");

  return [o, contrast, decolor, &g]() {
    // raking is the default where the mesh gives the tangent frames; without a mesh, relief.
    if (o->charts_from.empty() && decolor->count() == 0) o->decolor = "relief";
    // Option values first: nothing is read or written when one is wrong.
    if (o->input != "normal" && o->input != "relief") throw UsageError("--input must be normal or relief, not '" + o->input + "'");
    const auto method = parse_decolor_method(o->decolor);
    if (!method) throw UsageError("unknown --decolor '" + o->decolor + "' (expected " + names_of(decolor_method_names()) + ")");
    const auto mode = parse_fuse_mode(o->mode);
    if (!mode) throw UsageError("unknown --mode '" + o->mode + "' (expected " + names_of(fuse_mode_names()) + ")");
    auto unit = [](float v) { return v >= 0.f && v <= 1.f; };
    if (!unit(o->contrast)) throw UsageError("--contrast must be in [0, 1]");
    if (!unit(o->base_opacity) || !unit(o->top_opacity)) throw UsageError("--base-opacity and --top-opacity must be in [0, 1]");
    const std::string ext = extension_of(o->output);
    if (ext != "png" && ext != "jpg" && ext != "jpeg" && ext != "tga" && ext != "bmp" && ext != "tif" && ext != "tiff")
      throw UsageError(o->output, "the fused texture is 8-bit sRGB: write .png, .jpg, .tga, .bmp or .tiff");
    if (!o->save_relief.empty() && extension_of(o->save_relief) != "png")
      throw UsageError(o->save_relief, "--save-relief writes a 16-bit PNG (.png)");
    const bool normal_input = o->input == "normal";
    if (normal_input && *method == DecolorMethod::raking && o->charts_from.empty())
      throw UsageError("--decolor raking needs --charts-from MESH (the mesh whose tangent frames the normal map uses)");
    Vec3f light{0.f, 1.f, 0.5f};
    if (!o->light.empty()) light = parse_direction(o->light, "--light");

    const auto t0 = std::chrono::steady_clock::now();
    const Image diffuse = diffuse_u8(io::read_image(o->diffuse), o->diffuse);
    const Image second = io::read_image(o->second);
    if (second.width != diffuse.width || second.height != diffuse.height)
      throw Error(o->second, std::to_string(second.width) + "x" + std::to_string(second.height) +
                                 " differs from the diffuse texture's " + std::to_string(diffuse.width) + "x" +
                                 std::to_string(diffuse.height));
    if (normal_input && second.channels < 3)
      throw Error(o->second, "a normal map must be RGB or RGBA (it has " + std::to_string(second.channels) + " channel(s))");
    std::vector<int32_t> charts;
    size_t chart_count = 1;
    Image directions;
    if (!o->charts_from.empty()) {
      Mesh mesh = io::read_mesh(o->charts_from);
      if (mesh.uv.empty()) throw Error(o->charts_from, "the mesh has no UVs");
      charts = texel_chart_map(mesh, diffuse.width, diffuse.height);
      std::vector<int32_t> ids;
      for (int32_t c : charts)
        if (c >= 0 && (ids.empty() || ids.back() != c)) ids.push_back(c);
      std::sort(ids.begin(), ids.end());
      chart_count = size_t(std::unique(ids.begin(), ids.end()) - ids.begin());
      if (chart_count == 0) throw Error(o->charts_from, "no UV triangle covers a texel of the texture");
      if (normal_input && *method == DecolorMethod::raking) {
        // The frames the map was baked in: the mesh's own tangents (a GLB from bake or morph
        // carries them), else MikkTSpace ones as bake computes them.
        if (mesh.normal.empty()) compute_normals(mesh), mesh.tangent = {};
        if (mesh.tangent.empty()) compute_tangents(mesh);
        directions = tangent_light_directions(mesh, diffuse.width, diffuse.height, light);
      }
    }
    const double s_read = seconds_since(t0);

    auto t = std::chrono::steady_clock::now();
    DecolorOptions dopt;
    dopt.light_directions = directions.empty() ? nullptr : &directions;
    Image relief = normal_input ? decolorize_normal_map(second, charts, *method, dopt) : relief_f32(second);
    const double s_decolor = seconds_since(t);
    t = std::chrono::steady_clock::now();
    const bool enhance = normal_input || contrast->count() > 0;
    if (enhance) {
      ContrastOptions co;
      co.amount = o->contrast;
      relief = enhance_contrast(relief, charts, co);
    }
    const double s_contrast = seconds_since(t);
    t = std::chrono::steady_clock::now();
    FuseOptions fo;
    fo.mode = *mode;
    fo.base_opacity = o->base_opacity;
    fo.top_opacity = o->top_opacity;
    const Image fused = fuse_relief(diffuse, relief, charts, fo);
    const double s_fuse = seconds_since(t);

    // Encode everything before writing anything, so a failure leaves no partial output.
    std::vector<uint8_t> out_bytes, relief_bytes;
    try {
      out_bytes = io::encode_image(fused, extension_of(o->output));
      if (!o->save_relief.empty()) relief_bytes = io::encode_image(relief_u16(relief), "png");
    } catch (const Error& e) {
      throw Error(o->output, e.message());
    }
    write_file_atomic(o->output, out_bytes.data(), out_bytes.size());
    if (!o->save_relief.empty()) write_file_atomic(o->save_relief, relief_bytes.data(), relief_bytes.size());

    nlohmann::ordered_json j;
    j["diffuse"] = o->diffuse;
    j[normal_input ? "normal_map" : "relief"] = o->second;
    j["output"] = o->output;
    j["width"] = diffuse.width;
    j["height"] = diffuse.height;
    j["channels"] = diffuse.channels;
    j["charts"] = chart_count;
    j["charts_from"] = o->charts_from.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(o->charts_from);
    j["decolor"] = normal_input ? nlohmann::ordered_json(o->decolor) : nlohmann::ordered_json();
    j["contrast"] = enhance ? nlohmann::ordered_json(o->contrast) : nlohmann::ordered_json();
    j["mode"] = o->mode;
    j["base_opacity"] = o->base_opacity;
    j["top_opacity"] = o->top_opacity;
    j["delta_e2000"] = mean_delta_e2000(fused, diffuse, charts);
    j["saved_relief"] = o->save_relief.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(o->save_relief);
    j["seconds"] = {{"read", s_read}, {"decolor", s_decolor}, {"contrast", s_contrast}, {"fuse", s_fuse},
                    {"total", seconds_since(t0)}};
    if (!o->report.empty()) {
      const std::string text = j.dump(1) + "\n";
      write_file_atomic(o->report, text.data(), text.size());
    }
    if (o->json) {
      std::printf("%s\n", j.dump(1).c_str());
    } else if (!g.quiet) {
      std::fprintf(stderr, "wrote %s: %dx%d, %zu chart(s), %s, %.3f s\n", o->output.c_str(), diffuse.width,
                   diffuse.height, chart_count, o->mode.c_str(), double(j["seconds"]["total"]));
    }
    return 0;
  };
}

}  // namespace texforge::cli
