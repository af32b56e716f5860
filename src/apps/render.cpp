// texforge render MODEL -o OUT.png: headless snapshots through the CPU rasterizer (render/).
// One view (an orbit view or a calibrated camera), a turntable contact sheet, or turntable frames
// (images + masks + cameras.json) that texforge capture and the tests read back.
#include <CLI/CLI.hpp>

#include <cctype>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/cameras.hpp"
#include "io/io.hpp"
#include "render/render.hpp"

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Comma-separated numbers ("30,20" or "30,20,1.5"); nullopt unless there are min..max of them,
// all finite.
std::optional<std::vector<double>> parse_numbers(const std::string& s, size_t min, size_t max, char sep = ',') {
  std::vector<double> out;
  const char* p = s.data();
  const char* end = p + s.size();
  while (p <= end) {
    const char* q = std::find(p, end, sep);
    double v = 0;
    const auto r = std::from_chars(p, q, v);
    if (r.ec != std::errc() || r.ptr != q || !std::isfinite(v)) return std::nullopt;
    out.push_back(v);
    if (q == end) break;
    p = q + 1;
  }
  if (out.size() < min || out.size() > max) return std::nullopt;
  return out;
}


// The camera called `key` (its name, file name or stem), else the one at index `key`.
const io::CameraView& pick_camera(const io::CameraSet& set, const std::string& key, const std::string& file) {
  for (const io::CameraView& v : set.views) {
    const fs::path p(v.name);
    if (v.name == key || p.filename().string() == key || p.stem().string() == key) return v;
  }
  size_t index = 0;
  const auto r = std::from_chars(key.data(), key.data() + key.size(), index);
  if (r.ec == std::errc() && r.ptr == key.data() + key.size() && !key.empty()) {
    if (index < set.views.size()) return set.views[index];
    throw Error(file, "camera index " + key + " is out of range (" + std::to_string(set.views.size()) + " cameras)");
  }
  throw Error(file, "no camera named '" + key + "' (" + std::to_string(set.views.size()) + " cameras, first '" +
                        set.views[0].name + "')");
}

// RGBA -> RGB (the background is already composited in) or the alpha channel alone.
Image drop_alpha(const Image& rgba) {
  Image out = make_image(rgba.width, rgba.height, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0, n = size_t(rgba.width) * rgba.height; i < n; ++i)
    for (int c = 0; c < 3; ++c) out.data[i * 3 + size_t(c)] = rgba.data[i * 4 + size_t(c)];
  return out;
}
// Binary mask: 255 where at least half of the pixel's samples hit the object.
Image alpha_mask(const Image& rgba) {
  Image out = make_image(rgba.width, rgba.height, 1, PixelType::u8, ColorSpace::linear);
  for (size_t i = 0, n = size_t(rgba.width) * rgba.height; i < n; ++i) out.data[i] = rgba.data[i * 4 + 3] >= 128 ? 255 : 0;
  return out;
}

// CLI11 validators, so malformed values are usage errors (exit 2) named by their option.
CLI::Validator view_check() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        const auto n = parse_numbers(v, 2, 3);
        return n && (n->size() == 2 || (*n)[2] > 0) ? "" : "must be AZ,EL or AZ,EL,DIST with DIST > 0 (got '" + v + "')";
      },
      "AZ,EL[,DIST]");
}
CLI::Validator size_check() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        const auto wh = parse_numbers(v, 2, 2, 'x');
        const bool ok = wh && std::all_of(wh->begin(), wh->end(), [](double d) { return d >= 1 && d <= 16384 && d == std::floor(d); });
        return ok ? "" : "must be WxH with integers 1-16384 (got '" + v + "')";
      },
      "WxH");
}
CLI::Validator background_check() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        if (v == "transparent") return "";
        const auto rgb = parse_numbers(v, 3, 3);
        const bool ok = rgb && std::all_of(rgb->begin(), rgb->end(), [](double d) { return d >= 0 && d <= 255; });
        return ok ? "" : "must be R,G,B with values 0-255, or 'transparent' (got '" + v + "')";
      },
      "R,G,B|transparent");
}

std::string frame_name(int i, int count) {
  const int digits = std::max(3, int(std::to_string(count - 1).size()));
  std::string s = std::to_string(i);
  return std::string(size_t(std::max(0, digits - int(s.size()))), '0') + s + ".png";
}

}  // namespace

Run add_render(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string model, output, view = "30,20,1", size, shading = "textured", background = "255,255,255";
    std::string cameras, camera = "0", frames, elevation = "20", report;
    double fov = 40;
    int samples = 4, turntable = 0, columns = 0;
    bool json = false, half_pixel = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("MODEL", o->model, "Mesh to render (.obj .ply .off .stl .wrl .gltf .glb)")->required();
  app.add_option("-o,--output", o->output, "Image to write (.png; a contact sheet with --turntable)");
  auto* view = app.add_option("--view", o->view, "Orbit view AZ,EL[,DIST]: degrees around +y from +z, degrees up, "
                                                 "distance as a multiple of the distance at which the bounding box fits (DIST also sets --turntable's)")
                   ->check(view_check())
                   ->capture_default_str();
  auto* size = app.add_option("--size", o->size, "Image size WxH (default 512x512; 256x256 per contact-sheet cell)")
                   ->check(size_check());
  app.add_option("--fov", o->fov, "Vertical field of view in degrees (orbit views)")->check(CLI::Range(1.0, 170.0))->capture_default_str();
  app.add_option("--shading", o->shading, "textured (unlit base colour), lit (base colour + normal and occlusion maps, Lambert: previews a bake), shaded (Lambert), normals or mask")
      ->check(CLI::IsMember({"textured", "lit", "shaded", "normals", "mask"}))
      ->capture_default_str();
  app.add_option("--background", o->background, "Background R,G,B (0-255) or 'transparent'")
      ->check(background_check())
      ->capture_default_str();
  app.add_option("--samples", o->samples, "Samples per pixel: 1, 4 or 16")->check(CLI::IsMember({1, 4, 16}))->capture_default_str();
  auto* cams = app.add_option("--cameras", o->cameras,
                              "Render from a calibrated camera (COLMAP, Middlebury par.txt, Bundler, MVE .cam, OpenMVS, JSON), "
                              "at its image size");
  auto* camera = app.add_option("--camera", o->camera, "Which camera of --cameras: name or index")->capture_default_str();
  app.add_flag("--middlebury-half-pixel", o->half_pixel, "Middlebury par.txt written with pixel centres at +0.5 (mvtex scenes)");
  auto* turn = app.add_option("--turntable", o->turntable, "N views around +y (azimuths 0, 360/N, ...) per elevation")
                   ->check(CLI::Range(1, 4096));
  auto* elevation = app.add_option("--elevation", o->elevation, "Turntable elevation in degrees; a list (10,40) makes one ring per elevation")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            const auto e = parse_numbers(v, 1, 16);
            const bool ok = e && std::all_of(e->begin(), e->end(), [](double d) { return d >= -90 && d <= 90; });
            return ok ? "" : "must be up to 16 comma-separated degrees in [-90, 90] (got '" + v + "')";
          },
          "DEG[,DEG...]"))
      ->capture_default_str();
  auto* columns = app.add_option("--columns", o->columns, "Contact-sheet columns (default ceil(sqrt(N)))")->check(CLI::Range(1, 4096));
  auto* frames = app.add_option("--frames", o->frames, "With --turntable: write DIR/images/NNN.png, DIR/masks/NNN.png, DIR/cameras.json");
  app.add_option("--report", o->report, "Write a JSON report to this file");
  app.add_flag("--json", o->json, "Print a JSON report on stdout");
  cams->excludes(view)->excludes(size)->excludes(turn);
  frames->needs(turn);
  elevation->needs(turn);
  columns->needs(turn);
  camera->needs(cams);
  return [o, &g]() {
    if (o->output.empty() && o->frames.empty()) {
      print_error("render: give -o OUT.png (or --turntable N --frames DIR)");
      return 2;
    }
    if (!o->output.empty()) {  // the output type is an option value: checked before any work
      std::string ext = extension_of(o->output);
      for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
      if (ext != "png" && ext != "jpg" && ext != "jpeg" && ext != "bmp" && ext != "tga" && ext != "tif" && ext != "tiff")
        throw UsageError(o->output, "render writes an 8-bit image: .png, .jpg, .bmp, .tga or .tif");
    }
    if (o->background == "transparent" && !o->output.empty()) {
      const std::string ext = extension_of(o->output);
      if (ext == "jpg" || ext == "jpeg" || ext == "bmp")
        throw UsageError(o->output, "a transparent background needs an image format with alpha (.png, .tif, .tga)");
    }
    const auto t_load = std::chrono::steady_clock::now();
    RenderOptions ro;
    ro.samples = o->samples;
    ro.shading = o->shading == "shaded"   ? Shading::shaded
                 : o->shading == "normals" ? Shading::normals
                 : o->shading == "mask"    ? Shading::mask
                 : o->shading == "lit"     ? Shading::lit
                                           : Shading::textured;
    if (o->background == "transparent") {
      ro.transparent = true;
    } else {
      const auto rgb = parse_numbers(o->background, 3, 3);  // validated by background_check
      ro.background = {float((*rgb)[0] / 255), float((*rgb)[1] / 255), float((*rgb)[2] / 255)};
    }
    int width = o->turntable > 0 && o->frames.empty() ? 256 : 512, height = width;
    if (!o->size.empty()) {
      const auto wh = parse_numbers(o->size, 2, 2, 'x');  // validated by size_check
      width = int((*wh)[0]), height = int((*wh)[1]);
    }
    const auto v = parse_numbers(o->view, 2, 3);  // validated by view_check

    io::ReadReport rr;
    const Mesh mesh = io::read_mesh(o->model, &rr);
    for (const std::string& w : rr.warnings) print_warning(w);
    if (mesh.triangles.empty()) throw Error(o->model, "mesh has no triangles");
    const std::vector<Image> textures = ro.shading == Shading::textured || ro.shading == Shading::lit ? load_textures(mesh, o->model) : std::vector<Image>{};
    const Bounds b = bounds(mesh);

    std::vector<Camera> cameras;
    std::string camera_name;
    if (!o->cameras.empty()) {
      io::CameraReadOptions co;
      if (o->half_pixel) co.middlebury_pixel_centers = io::PixelCenters::half;
      co.require_images = false;
      const io::CameraSet set = io::read_cameras(o->cameras, "", co);
      for (const std::string& w : set.warnings) print_warning(w);
      const io::CameraView& cv = pick_camera(set, o->camera, o->cameras);
      cameras.push_back(cv.camera);
      camera_name = cv.name;
      const Camera& c = cv.camera;
      if ((c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0) && !g.quiet && !o->json)
        print_warning(o->cameras + ": camera '" + cv.name + "' has lens distortion: rendered as its undistorted pinhole image");
    } else if (o->turntable > 0) {
      cameras = turntable_cameras(b, o->turntable, *parse_numbers(o->elevation, 1, 16), v->size() == 3 ? (*v)[2] : 1.0,
                                  width, height, o->fov);
    } else {
      cameras.push_back(orbit_camera(b, (*v)[0], (*v)[1], v->size() == 3 ? (*v)[2] : 1.0, width, height, o->fov));
    }
    const double seconds_load = seconds_since(t_load);

    const auto t_render = std::chrono::steady_clock::now();
    std::vector<RenderReport> reports;
    std::vector<Image> images = render_views(mesh, cameras, textures, ro, &reports);
    const double seconds_render = seconds_since(t_render);
    if ((ro.shading == Shading::textured || ro.shading == Shading::lit) && !reports[0].textured && !o->json && !g.quiet)
      print_warning(o->model + ": no texture or vertex colours to show: rendered shaded");

    const auto t_write = std::chrono::steady_clock::now();
    if (!o->frames.empty()) {
      const fs::path dir(o->frames);
      fs::create_directories(dir / "images");
      fs::create_directories(dir / "masks");
      io::CameraSet set;
      for (size_t i = 0; i < images.size(); ++i) {
        const std::string name = frame_name(int(i), int(images.size()));
        const std::string image_path = (dir / "images" / name).string();
        io::write_image(ro.transparent ? images[i] : drop_alpha(images[i]), image_path);
        io::write_image(alpha_mask(images[i]), (dir / "masks" / name).string());
        set.views.push_back({name, image_path, cameras[i]});
      }
      io::write_cameras(set, (dir / "cameras.json").string(), io::CameraFormat::json);
    }
    if (!o->output.empty()) {
      const Image out = images.size() == 1 ? std::move(images[0]) : contact_sheet(images, o->columns, ro.background);
      io::write_image(ro.transparent ? out : drop_alpha(out), o->output);
    }
    const double seconds_write = seconds_since(t_write);

    uint64_t covered = 0, pixels = 0;
    for (size_t i = 0; i < cameras.size(); ++i) covered += reports[i].pixels_covered, pixels += uint64_t(cameras[i].width) * cameras[i].height;
    if (o->json || !o->report.empty()) {
      nlohmann::ordered_json j;
      j["model"] = o->model;
      if (!o->output.empty()) j["output"] = o->output;
      if (!o->frames.empty()) j["frames"] = o->frames;
      if (!o->cameras.empty()) j["cameras"] = o->cameras, j["camera"] = camera_name;
      j["views"] = cameras.size();
      j["width"] = cameras[0].width;
      j["height"] = cameras[0].height;
      j["shading"] = o->shading;
      j["samples"] = o->samples;
      j["faces"] = mesh.triangles.size();
      j["textured"] = reports[0].textured;
      j["pixels_covered"] = covered;
      j["coverage_fraction"] = pixels ? double(covered) / double(pixels) : 0.0;
      nlohmann::ordered_json per = nlohmann::ordered_json::array();
      for (const RenderReport& r : reports)
        per.push_back({{"pixels_covered", r.pixels_covered}, {"coverage", r.coverage}, {"triangles_drawn", r.triangles_drawn},
                       {"triangles_clipped", r.triangles_clipped}, {"seconds", r.seconds}});
      j["per_view"] = per;
      j["seconds"] = {{"load", seconds_load}, {"render", seconds_render}, {"write", seconds_write}};
      if (!o->report.empty()) {
        const std::string text = j.dump(1) + "\n";
        write_file_atomic(o->report, text.data(), text.size());
      }
      if (o->json) std::printf("%s\n", j.dump(1).c_str());
    }
    if (!o->json && !g.quiet) {
      std::fprintf(stderr, "rendered %zu view%s of %s at %dx%d (%s, %d samples): %.1f%% of pixels covered, %.1f ms\n",
                   cameras.size(), cameras.size() == 1 ? "" : "s", o->model.c_str(), cameras[0].width, cameras[0].height,
                   o->shading.c_str(), o->samples, pixels ? 100.0 * double(covered) / double(pixels) : 0.0, 1000 * seconds_render);
    }
    return 0;
  };
}

// The decoded images of a mesh's textures (an empty Image where one cannot be read: a warning,
// and that material renders untextured).
std::vector<Image> load_textures(const Mesh& m, const std::string& name) {
  std::vector<Image> out(m.textures.size());
  for (size_t i = 0; i < m.textures.size(); ++i) {
    const Texture& t = m.textures[i];
    try {
      if (!t.data.empty())
        out[i] = io::decode_image(t.data, name + ": " + (t.uri.empty() ? "embedded image" : t.uri));
      else if (!t.path.empty())
        out[i] = io::read_image(t.path);
    } catch (const Error& e) {
      print_warning(e.what());
    }
  }
  return out;
}

}  // namespace texforge::cli
