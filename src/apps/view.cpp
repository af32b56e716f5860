// texforge view MODEL [--photos CAMS --images DIR]: the web viewer on a local HTTP server (or,
// with --export DIR, the same files as a static folder a shop can host).
#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <filesystem>

#include "apps/commands.hpp"
#include "apps/photo_views.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/cameras.hpp"
#include "io/io.hpp"
#include "render/render.hpp"
#include "web/http.hpp"
#include "web/site.hpp"

extern char** environ;

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;

std::atomic<bool> stop_requested{false};
extern "C" void on_stop_signal(int) { stop_requested = true; }

// The model as GLB bytes: a .glb as it is, any other mesh format converted through a temporary file.
std::string model_glb(const std::string& path) {
  if (extension_of(path) == "glb") {
    const std::vector<char> bytes = read_file(path);
    if (bytes.size() < 12 || std::string_view(bytes.data(), 4) != "glTF") throw Error(path, "not a GLB file (no glTF header)");
    return std::string(bytes.begin(), bytes.end());
  }
  io::ReadReport rr;
  const Mesh mesh = io::read_mesh(path, &rr);
  for (const std::string& w : rr.warnings) print_warning(w);
  const fs::path tmp = fs::temp_directory_path() / ("texforge_view_" + std::to_string(::getpid()) + ".glb");
  try {
    io::write_mesh(mesh, tmp.string());
    const std::vector<char> bytes = read_file(tmp.string());
    fs::remove(tmp);
    return std::string(bytes.begin(), bytes.end());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

// ---- embed: the poster, rendered in-process by texforge render's rasterizer from the element's
// initial camera (camera-orbit; the same orbit convention and fitting distance as embed.js), so
// that the swap from poster to 3D does not jump. Unlit base colour (shaded when untextured).
std::string embed_poster_png(const std::string& model, const web::EmbedOptions& e, const Vec3f& background) {
  io::ReadReport rr;
  const Mesh mesh = io::read_mesh(model, &rr);
  if (mesh.triangles.empty()) throw Error(model, "mesh has no triangles: no poster to render");
  const std::vector<Image> textures = load_textures(mesh, model);
  const Camera cam = orbit_camera(bounds(mesh), e.azimuth, e.elevation, e.distance, e.poster_width, e.poster_height, 40);
  RenderOptions ro;
  ro.samples = 16;
  ro.background = background;
  const Image rgba = render(mesh, cam, textures, ro);
  Image rgb = make_image(rgba.width, rgba.height, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0, n = size_t(rgba.width) * rgba.height; i < n; ++i)
    for (int c = 0; c < 3; ++c) rgb.data[i * 3 + size_t(c)] = rgba.data[i * 4 + size_t(c)];
  const std::vector<uint8_t> png = io::encode_image(rgb, ".png");
  return std::string(png.begin(), png.end());
}

// "A,B[,C]" / "WxH" -> numbers; nullopt unless min..max finite numbers.
std::optional<std::vector<double>> embed_numbers(const std::string& s, size_t min, size_t max, char sep) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = std::min(s.find(sep, start), s.size());
    const std::string part = s.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(part.c_str(), &stop);
    if (part.empty() || stop != part.c_str() + part.size() || !std::isfinite(v)) return std::nullopt;
    out.push_back(v);
    start = end + 1;
  }
  if (out.size() < min || out.size() > max) return std::nullopt;
  return out;
}

// look (issue 14): --start-view is AZ,EL (two finite numbers, |EL| <= 90) or the name of a photo.
void check_start_view(const std::string& text, const io::CameraSet& cams) {
  if (text.empty()) return;
  const size_t comma = text.find(',');
  if (comma != std::string::npos) {
    const std::string a = text.substr(0, comma), e = text.substr(comma + 1);
    char *end_a = nullptr, *end_e = nullptr;
    const double az = std::strtod(a.c_str(), &end_a), el = std::strtod(e.c_str(), &end_e);
    if (!a.empty() && !e.empty() && *end_a == 0 && *end_e == 0) {
      if (!std::isfinite(az) || !std::isfinite(el) || std::abs(el) > 90)
        throw UsageError("--start-view " + text, "AZ,EL: elevation must lie in [-90, 90] degrees");
      return;
    }
  }
  const auto base = [](const std::string& n) { return fs::path(n).replace_extension().string(); };
  for (const io::CameraView& v : cams.views)
    if (v.name == text || base(v.name) == base(text)) return;
  throw UsageError("--start-view " + text, cams.views.empty() ? "not AZ,EL (and there are no --photos to name)"
                                                         : "neither AZ,EL nor the name of a photo of --photos");
}

}  // namespace

// Opens the URL in the user's browser when there is a desktop to show it on (xdg-open without
// one may start a text browser in this terminal). Does not wait for it.
void open_browser(const std::string& url, const char* command) {
  if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY")) {
    std::fprintf(stderr, "texforge %s: no display: open %s in a browser\n", command, url.c_str());
    return;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid;
  char* argv[] = {const_cast<char*>("xdg-open"), const_cast<char*>(url.c_str()), nullptr};
  if (posix_spawnp(&pid, "xdg-open", &actions, nullptr, argv, environ) != 0)
    std::fprintf(stderr, "texforge %s: could not run xdg-open: open %s in a browser\n", command, url.c_str());
  posix_spawn_file_actions_destroy(&actions);
}

Run add_view(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string model, cameras, images, masks, host = "127.0.0.1", export_dir;
    int port = 0;
    bool no_browser = false, half_pixel = false;
    web::SiteOptions site;
    // embed
    bool embed = false, auto_rotate = false;
    std::string alt, embed_view = "30,20,1.1", embed_size = "800x600", embed_background = "255,255,255";
  };
  auto o = std::make_shared<Opts>();
  app.add_option("MODEL", o->model, "Model to show (.glb as it is; other mesh formats are converted to GLB)")->required();
  auto* photos = app.add_option("--photos,--cameras", o->cameras,
                                "Cameras of the photographed views (any format texforge reads): presentation mode");
  app.add_option("--images", o->images, "Folder the photos are looked up in (default: as the camera file says)")->needs(photos);
  app.add_option("--masks", o->masks,
                 "Folder of the photos' silhouettes (<image stem>.png, >= 128 = object): the photos are shown matted over "
                 "the 3D view's background (one background for photos and 3D)")
      ->needs(photos);
  app.add_option("--port", o->port, "Port (default: a free one)")->check(CLI::Range(0, 65535));
  app.add_option("--host", o->host, "Address to listen on (127.0.0.1: this machine only)")->capture_default_str();
  app.add_flag("--no-browser", o->no_browser, "Do not open a browser");
  app.add_option("--export", o->export_dir, "Write a static folder (index.html, viewer.js, model, photos, views.json) and exit");
  app.add_option("--snap-degrees", o->site.snap_degrees, "Presentation mode snaps to a photo within this angle")
      ->check(CLI::Range(0.0, 90.0))->capture_default_str();
  app.add_flag("--middlebury-half-pixel", o->half_pixel, "Middlebury par.txt written with pixel centres at +0.5 (mvtex scenes)");
  // ---- embed ----
  CLI::Option* embed_bg = nullptr;
  auto* embed = app.add_flag("--embed", o->embed,
                             "With --export: an embeddable viewer (texforge-embed.js, model.glb, poster.png, snippet.html, "
                             "a demo index.html; opens from file:// too) instead of the full page");
  app.add_option("--alt", o->alt, "With --embed: text alternative of the model (default: the model's file name)")->needs(embed);
  app.add_option("--embed-view", o->embed_view, "With --embed: initial camera AZ,EL[,DIST] (texforge render --view's convention)")
      ->needs(embed)->check(CLI::Validator([](std::string& v) -> std::string {
        const auto n = embed_numbers(v, 2, 3, ',');
        return n && (n->size() == 2 || (*n)[2] > 0) ? "" : "must be AZ,EL or AZ,EL,DIST with DIST > 0 (got '" + v + "')";
      }, "AZ,EL[,DIST]"))->capture_default_str();
  app.add_option("--embed-size", o->embed_size, "With --embed: poster size WxH (the element's aspect ratio)")
      ->needs(embed)->check(CLI::Validator([](std::string& v) -> std::string {
        const auto n = embed_numbers(v, 2, 2, 'x');
        const bool ok = n && std::all_of(n->begin(), n->end(), [](double d) { return d >= 16 && d <= 4096 && d == std::floor(d); });
        return ok ? "" : "must be WxH with integers 16-4096 (got '" + v + "')";
      }, "WxH"))->capture_default_str();
  embed_bg = app.add_option("--embed-background", o->embed_background,
                            "With --embed: background R,G,B (0-255; default: the photos' backdrop when it is one colour "
                            "and there are no --masks, else white)")
      ->needs(embed)->check(CLI::Validator([](std::string& v) -> std::string {
        const auto n = embed_numbers(v, 3, 3, ',');
        const bool ok = n && std::all_of(n->begin(), n->end(), [](double d) { return d >= 0 && d <= 255 && d == std::floor(d); });
        return ok ? "" : "must be R,G,B with integers 0-255 (got '" + v + "')";
      }, "R,G,B"))->capture_default_str();
  app.add_flag("--auto-rotate", o->auto_rotate, "With --embed: the model turns slowly until touched")->needs(embed);
  // look (issue 14): customer mode and the first view.
  app.add_option("--ui", o->site.ui, "full: with the developer panel; minimal: customer mode (the model and photos only)")
      ->check(CLI::IsMember({"full", "minimal"}))->capture_default_str();
  app.add_option("--start-view", o->site.start_view,
                 "First view: AZ,EL (degrees around the orbit up axis from the first photo, else from +Z; degrees up) "
                 "or the name of a photo of --photos");
  return [o, &g, embed_bg]() {
    if (o->embed && o->export_dir.empty()) throw UsageError("--embed needs --export DIR (the folder to write)");
    io::CameraSet cams;
    if (!o->cameras.empty()) {
      io::CameraReadOptions co;
      if (o->half_pixel) co.middlebury_pixel_centers = io::PixelCenters::half;
      cams = io::read_cameras(o->cameras, o->images, co);
      for (const std::string& w : cams.warnings) print_warning(w);
      if (cams.views.empty()) throw Error(o->cameras, "no cameras");
    }
    check_start_view(o->site.start_view, cams);
    if (!o->masks.empty())
      for (const io::CameraView& v : cams.views) o->site.mask_paths.push_back(mask_path(o->masks, v.name).string());
    if (o->embed) {  // ---- embed ----
      web::EmbedOptions e;
      const auto v = *embed_numbers(o->embed_view, 2, 3, ',');
      const auto wh = *embed_numbers(o->embed_size, 2, 2, 'x');
      auto rgb = *embed_numbers(o->embed_background, 3, 3, ',');
      // One background (issue 14): without masks, the photos' own backdrop when it is one colour.
      if (embed_bg->count() == 0 && o->masks.empty() && !cams.views.empty())
        if (const auto c = web::uniform_border_colour(io::read_image(cams.views[0].image_path)))
          rgb = {double((*c)[0]), double((*c)[1]), double((*c)[2])};
      e.azimuth = v[0], e.elevation = v[1], e.distance = v.size() == 3 ? v[2] : 1.1;
      e.poster_width = int(wh[0]), e.poster_height = int(wh[1]);
      char hex[8];
      std::snprintf(hex, sizeof hex, "#%02x%02x%02x", int(rgb[0]), int(rgb[1]), int(rgb[2]));
      e.background = hex;
      e.background_rgb = {uint8_t(rgb[0]), uint8_t(rgb[1]), uint8_t(rgb[2])};
      e.auto_rotate = o->auto_rotate;
      e.alt = o->alt.empty() ? fs::path(o->model).stem().string() : o->alt;
      std::string glb = model_glb(o->model);
      e.poster_png = embed_poster_png(o->model, e, {float(rgb[0] / 255), float(rgb[1] / 255), float(rgb[2] / 255)});
      web::export_site(web::embed_site(web::embedded_viewer_page(), std::move(glb), cams, o->site, e), o->export_dir);
      if (!g.quiet)
        std::fprintf(stderr, "wrote %s: index.html (demo), snippet.html, texforge-embed.js, model.glb, poster.png%s (+ .js copies for file://)\n",
                     o->export_dir.c_str(), cams.views.empty() ? "" : ", views.json, photos/");
      return 0;
    }
    const web::Site site = web::viewer_site(web::embedded_viewer_page(), model_glb(o->model), cams, o->site);

    if (!o->export_dir.empty()) {
      web::export_site(site, o->export_dir);
      if (!g.quiet)
        std::fprintf(stderr, "wrote %s: index.html, viewer.js, model.glb, views.json, %zu photos (host it with any static web server)\n",
                     o->export_dir.c_str(), cams.views.size());
      return 0;
    }

    web::HttpServer server(site, {o->host, o->port});
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    // A browser that closes a connection mid-response must not kill the server.
    signal(SIGPIPE, SIG_IGN);
    std::printf("texforge view: serving %s at %s (Ctrl-C to stop)\n", o->model.c_str(), server.url().c_str());
    std::fflush(stdout);
    if (!o->no_browser) open_browser(server.url(), "view");
    server.run(stop_requested);
    // Reap a finished xdg-open, if any.
    while (::waitpid(-1, nullptr, WNOHANG) > 0) {
    }
    if (!g.quiet) std::fprintf(stderr, "texforge view: stopped\n");
    return 0;
  };
}

}  // namespace texforge::cli
