// texforge map [MESH] [PHOTO]: the web viewer's page in mapping mode (the VRML face visualizer of
// ../shared/papers/vrml-face-texture-mapping.txt): the user loads a mesh and a photo, picks
// corresponding points on both, and Map runs the single-photo fit (texture_from_landmarks) here.
//
// The page talks to a small JSON API under /api/ (web/http.hpp's Api: bounded POST bodies):
//   GET  /views.json               {"mode": "map"}: how the page knows it is in mapping mode (the
//                                  viewer reads its views from the same file)
//   GET  /api/state                what is loaded (mesh, photo, landmarks from --landmarks, -o)
//   POST /api/mesh?name=FILE       the file's bytes -> {name, vertices, triangles, colors, version}
//   GET  /api/mesh.bin             positions f32[3V], triangles u32[3T], colours f32[4V] if any:
//                                  the mesh with its own vertex ids, so a pick is a vertex id
//   POST /api/photo?name=FILE      the file's bytes (.bmp .png .jpg) -> {name, width, height, version}
//   GET  /api/photo.png            the photo, decoded by texforge and re-encoded for the browser
//   POST /api/map                  {landmarks: [{vertex, pixel}], projection} (io/landmarks.hpp's
//                                  schema plus "projection") -> the fit's residuals, RMS, warnings
//   GET  /api/result.glb           the textured mesh of the last Map
//   GET  /api/landmarks.json       the landmarks of the last Map (for `texforge texture`)
//   POST /api/save                 writes the result to -o and OUT.landmarks.json beside it
// Every failure is {"error": "one line"} with a 4xx status; the page shows the line.
#include <CLI/CLI.hpp>

#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/commands.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "io/landmarks.hpp"
#include "pipeline/pipeline.hpp"
#include "web/http.hpp"
#include "web/site.hpp"

namespace texforge::cli {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

std::atomic<bool> map_stop{false};
extern "C" void on_map_stop_signal(int) { map_stop = true; }

// The paper's checks on a file name: there is one, and it has one of the accepted types.
std::string checked_name(const std::optional<std::string>& name, const std::vector<std::string>& types, const char* what) {
  if (!name || name->empty()) throw Error(std::string("no ") + what + " file name given (empty path)");
  const std::string ext = extension_of(*name);
  for (const std::string& t : types)
    if (ext == t) return *name;
  std::string list;
  for (const std::string& t : types) list += (list.empty() ? "." : " .") + t;
  throw Error(*name, std::string("not a ") + what + " file: the types are " + list);
}

const std::vector<std::string> mesh_types = {"wrl", "vrml", "obj", "ply", "glb", "off", "stl"};
const std::vector<std::string> photo_types = {"bmp", "png", "jpg", "jpeg"};

Mesh checked_mesh(Mesh mesh, const std::string& name) {
  if (mesh.triangles.empty()) throw Error(name, "the mesh has no faces");
  return mesh;
}

Image checked_photo(Image img, const std::string& name) {
  if (img.type != PixelType::u8) throw Error(name, "photos must be 8-bit (this one has 16-bit or float pixels)");
  if (img.width < 8 || img.height < 8)
    throw Error(name, "the photo is " + std::to_string(img.width) + "x" + std::to_string(img.height) + ": too small to map");
  return img;
}

// The page's copy of the mesh: its own vertex ids, so a picked corner is the vertex to map.
std::string mesh_binary(const Mesh& m) {
  std::string out;
  out.reserve(m.positions.size() * 12 + m.triangles.size() * 12 + m.colors.size() * 16);
  auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
  for (const Vec3f& p : m.positions) put(&p.x, 4), put(&p.y, 4), put(&p.z, 4);
  for (const Tri& t : m.triangles) put(t.data(), 12);
  if (m.colors.size() == m.positions.size())
    for (const Vec4f& c : m.colors) put(&c.x, 4), put(&c.y, 4), put(&c.z, 4), put(&c.w, 4);
  return out;
}

LandmarkModel projection_model(const std::string& p) {
  if (p == "parallel" || p == "orthographic") return LandmarkModel::orthographic;
  if (p == "perspective") return LandmarkModel::perspective;
  if (p == "auto" || p == "automatic") return LandmarkModel::automatic;
  throw Error("projection must be parallel, perspective or auto (not '" + p + "')");
}

const char* landmark_model_option(const std::string& p) {
  return p == "parallel" ? "orthographic" : p == "perspective" ? "perspective" : "auto";
}

struct Loaded {
  std::string name, path;  // path: on disk when given on the command line, else empty (uploaded)
  int version = 0;
};

// What the page works on. One mutex guards it; Map copies what it needs and fits unlocked.
struct MapSession {
  std::mutex mutex;
  fs::path tmp;  // private folder for the GLB writer
  std::string output, projection = "auto";
  int resolution = 2048;
  Loaded mesh_info, photo_info;
  Mesh mesh;
  std::string mesh_bin;
  Image photo;
  std::string photo_png;
  std::vector<io::LandmarkEntry> start_landmarks;  // from --landmarks
  int version = 0;
  // The last Map:
  bool have_result = false;
  Mesh result;
  std::string result_glb, result_landmarks;
  std::mutex map_mutex;  // one Map at a time
};

json mesh_json(const MapSession& s) {
  json j;
  j["name"] = s.mesh_info.name;
  j["vertices"] = s.mesh.positions.size();
  j["triangles"] = s.mesh.triangles.size();
  j["colors"] = s.mesh.colors.size() == s.mesh.positions.size() && !s.mesh.colors.empty();
  j["version"] = s.mesh_info.version;
  return j;
}

json photo_json(const MapSession& s) {
  json j;
  j["name"] = s.photo_info.name;
  j["width"] = s.photo.width;
  j["height"] = s.photo.height;
  j["version"] = s.photo_info.version;
  return j;
}

void set_mesh(MapSession& s, Mesh mesh, const std::string& name, const std::string& path) {
  s.mesh_bin = mesh_binary(mesh);
  s.mesh = std::move(mesh);
  s.mesh_info = {name, path, ++s.version};
  s.have_result = false;
}

void set_photo(MapSession& s, Image photo, const std::string& name, const std::string& path) {
  const std::vector<uint8_t> png = io::encode_image(photo, ".png");
  s.photo_png.assign(png.begin(), png.end());
  s.photo = std::move(photo);
  s.photo_info = {name, path, ++s.version};
  s.have_result = false;
}

std::string glb_bytes(const Mesh& mesh, const fs::path& dir) {
  const fs::path file = dir / "result.glb";
  io::write_mesh(mesh, file.string());
  const std::vector<char> bytes = read_file(file.string());
  fs::remove(file);
  return std::string(bytes.begin(), bytes.end());
}

// The landmarks file of a Map: io/landmarks.hpp's schema, plus what `texforge texture` needs to
// reproduce it (mesh, image, landmark_model; the reader ignores keys it does not know).
std::string landmarks_file(const std::vector<io::LandmarkEntry>& entries, const std::string& mesh, const std::string& image,
                           const std::string& projection) {
  json j;
  j["mesh"] = mesh;
  j["image"] = image;
  j["landmark_model"] = landmark_model_option(projection);
  j["pixel_centers"] = "half";
  j["landmarks"] = json::array();
  for (const io::LandmarkEntry& e : entries) {
    json l;
    if (e.vertex >= 0) l["vertex"] = e.vertex;
    else l["point"] = {e.point.x, e.point.y, e.point.z};
    l["pixel"] = {e.pixel.x, e.pixel.y};
    j["landmarks"].push_back(std::move(l));
  }
  return j.dump(1) + "\n";
}

json run_map(MapSession& s, std::string_view body) {
  std::unique_lock busy(s.map_mutex, std::try_to_lock);
  if (!busy.owns_lock()) throw Error("a Map is already running");
  json req;
  try {
    req = json::parse(body);
  } catch (const std::exception& e) {
    throw Error(std::string("map request: not JSON: ") + e.what());
  }
  const std::string projection = req.contains("projection") && req["projection"].is_string() ? req["projection"].get<std::string>() : "auto";
  SinglePhotoOptions so;
  so.model = projection_model(projection);
  Mesh mesh;
  Image photo;
  std::string mesh_name, photo_name;
  int resolution, mesh_version, photo_version;
  {
    std::lock_guard lock(s.mutex);
    if (s.mesh.triangles.empty()) throw Error("load a mesh first");
    if (s.photo.width == 0) throw Error("load a photo first");
    mesh = s.mesh;
    photo = s.photo;
    mesh_name = s.mesh_info.name, photo_name = s.photo_info.name;
    mesh_version = s.mesh_info.version, photo_version = s.photo_info.version;
    resolution = s.resolution;
  }
  so.photo.resolution = resolution;
  const std::string pairs = "the picked pairs";  // what errors and warnings about the landmarks name
  const std::vector<io::LandmarkEntry> entries = io::parse_landmarks(body, pairs);
  const std::vector<Landmark> lm = mesh_landmarks(mesh, entries, pairs);
  SinglePhotoResult r = texture_from_landmarks(std::move(mesh), photo, Image{}, lm, so, {mesh_name, photo_name, pairs});
  std::string glb = glb_bytes(r.mesh, s.tmp);
  const std::string lmfile = landmarks_file(entries, mesh_name, photo_name, projection);
  const LandmarkFit& f = r.fit;
  json j;
  j["camera"] = f.orthographic ? "parallel" : "perspective";
  j["rms_px"] = f.rms_px;
  j["loo_rms_px"] = f.loo_rms_px >= 0 ? json(f.loo_rms_px) : json();
  j["residual_px"] = f.residual_px;
  j["facing"] = f.facing;
  j["hidden_landmarks"] = r.hidden_landmarks;
  j["faces"] = r.report.faces;
  j["faces_unseen"] = r.report.faces_unseen;
  j["warnings"] = r.warnings;
  {
    std::lock_guard lock(s.mutex);
    if (s.mesh_info.version != mesh_version || s.photo_info.version != photo_version) throw Error("the mesh or photo changed during Map: map again");
    s.result = std::move(r.mesh);
    s.result_glb = std::move(glb);
    s.result_landmarks = lmfile;
    s.have_result = true;
    j["version"] = ++s.version;
    s.projection = projection;
  }
  j["result"] = "api/result.glb?v=" + std::to_string(j["version"].get<int>());
  return j;
}

// OUT.glb -> OUT.landmarks.json (beside it).
std::string landmarks_path(const std::string& output) {
  const fs::path out(output);
  return (out.parent_path() / (out.stem().string() + ".landmarks.json")).string();
}

json run_save(MapSession& s) {
  std::lock_guard lock(s.mutex);
  if (s.output.empty()) throw Error("no output file: start `texforge map` with -o OUT.glb (or use Download)");
  if (!s.have_result) throw Error("nothing to save yet: press Map first");
  const fs::path out(s.output);
  Mesh m = s.result;
  std::vector<std::string> written;
  if (io::mesh_format_from_path(s.output) == io::MeshFormat::obj) {
    // OBJ: the texture as a PNG beside it (the MTL names it).
    Texture& t = m.textures.at(0);
    t.uri = out.stem().string() + "_texture.png";
    const fs::path png = (out.parent_path().empty() ? fs::path(".") : out.parent_path()) / t.uri;
    write_file_atomic(png.string(), t.data.data(), t.data.size());
    t.path = png.string();
    t.data.clear();
  }
  io::WriteReport wr;
  io::write_mesh(m, s.output, {}, &wr);
  for (const std::string& f : wr.files_written) written.push_back(f);
  if (written.empty()) written.push_back(s.output);
  const std::string lp = landmarks_path(s.output);
  write_file_atomic(lp, s.result_landmarks.data(), s.result_landmarks.size());
  written.push_back(lp);
  json j;
  j["written"] = written;
  const std::string mesh_arg = s.mesh_info.path.empty() ? s.mesh_info.name : s.mesh_info.path;
  const std::string photo_arg = s.photo_info.path.empty() ? s.photo_info.name : s.photo_info.path;
  j["command"] = "texforge texture " + mesh_arg + " --image " + photo_arg + " --landmarks " + lp + " --landmark-model " +
                 landmark_model_option(s.projection) + (s.resolution != 2048 ? " --resolution " + std::to_string(s.resolution) : "") +
                 " -o " + s.output;
  return j;
}

json state_json(MapSession& s) {
  std::lock_guard lock(s.mutex);
  json j;
  j["mode"] = "map";
  j["mesh"] = s.mesh.triangles.empty() ? json() : mesh_json(s);
  j["photo"] = s.photo.width == 0 ? json() : photo_json(s);
  j["projection"] = s.projection;
  j["output"] = s.output.empty() ? json() : json(s.output);
  j["landmarks_file"] = s.output.empty() ? json() : json(landmarks_path(s.output));
  j["landmarks"] = json::array();
  for (const io::LandmarkEntry& e : s.start_landmarks) j["landmarks"].push_back({{"vertex", e.vertex}, {"pixel", {e.pixel.x, e.pixel.y}}});
  return j;
}

web::HttpResponse json_response(int status, const json& j) { return {status, "application/json", j.dump() + "\n"}; }
web::HttpResponse bytes_response(const std::string& type, std::string bytes) { return {200, type, std::move(bytes)}; }

web::HttpResponse handle(MapSession& s, const web::HttpRequest& r, const std::string& path, std::string_view body) {
  const bool get = r.method == "GET" || r.method == "HEAD", post = r.method == "POST";
  try {
    if (path == "/api/state" && get) return json_response(200, state_json(s));
    if (path == "/api/mesh.bin" && get) {
      std::lock_guard lock(s.mutex);
      if (s.mesh.triangles.empty()) return json_response(404, {{"error", "no mesh loaded"}});
      return bytes_response("application/octet-stream", s.mesh_bin);
    }
    if (path == "/api/photo.png" && get) {
      std::lock_guard lock(s.mutex);
      if (s.photo_png.empty()) return json_response(404, {{"error", "no photo loaded"}});
      return bytes_response("image/png", s.photo_png);
    }
    if (path == "/api/result.glb" && get) {
      std::lock_guard lock(s.mutex);
      if (!s.have_result) return json_response(404, {{"error", "nothing mapped yet"}});
      return bytes_response("model/gltf-binary", s.result_glb);
    }
    if (path == "/api/landmarks.json" && get) {
      std::lock_guard lock(s.mutex);
      if (!s.have_result) return json_response(404, {{"error", "nothing mapped yet"}});
      return bytes_response("application/json", s.result_landmarks);
    }
    if (path == "/api/mesh" && post) {
      const std::string name = checked_name(web::query_value(r.target, "name"), mesh_types, "mesh");
      if (body.empty()) throw Error(name, "the file is empty");
      io::ReadReport rr;
      Mesh mesh = checked_mesh(io::read_mesh(body, *io::mesh_format_from_path(name), io::Source{name, "", {}}, &rr), name);
      std::lock_guard lock(s.mutex);
      set_mesh(s, std::move(mesh), name, "");
      json j = mesh_json(s);
      j["warnings"] = rr.warnings;
      return json_response(200, j);
    }
    if (path == "/api/photo" && post) {
      const std::string name = checked_name(web::query_value(r.target, "name"), photo_types, "photo");
      if (body.empty()) throw Error(name, "the file is empty");
      Image img;
      try {
        img = io::decode_image(std::vector<uint8_t>(body.begin(), body.end()), name);
      } catch (const Error& e) {
        throw Error(std::string("image load error: ") + e.what());
      }
      img = checked_photo(std::move(img), name);
      std::lock_guard lock(s.mutex);
      set_photo(s, std::move(img), name, "");
      return json_response(200, photo_json(s));
    }
    if (path == "/api/map" && post) return json_response(200, run_map(s, body));
    if (path == "/api/save" && post) return json_response(200, run_save(s));
    if (path == "/api/state" || path == "/api/mesh.bin" || path == "/api/photo.png" || path == "/api/result.glb" ||
        path == "/api/landmarks.json" || path == "/api/mesh" || path == "/api/photo" || path == "/api/map" || path == "/api/save")
      return json_response(405, {{"error", r.method + " is not allowed on " + path}});
    return json_response(404, {{"error", "no such API: " + path}});
  } catch (const Error& e) {
    return json_response(422, {{"error", e.what()}});
  } catch (const std::bad_alloc&) {
    return json_response(413, {{"error", "out of memory for this file"}});
  } catch (const std::exception& e) {  // a bug or the file system (the temporary folder): still one line
    return json_response(500, {{"error", std::string("internal error: ") + e.what()}});
  }
}

}  // namespace

Run add_map(CLI::App& app, const GlobalOptions& g) {
  struct Opts {
    std::string mesh, photo, output, landmarks, projection = "auto", host = "127.0.0.1";
    int port = 0, resolution = 2048;
    bool no_browser = false;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("MESH", o->mesh, "Mesh to load at start (.wrl .obj .ply .glb .off .stl; or open one in the page)");
  app.add_option("PHOTO", o->photo, "Photo to load at start (.bmp .png .jpg)");
  app.add_option("-o,--output", o->output, "Where Save writes the textured mesh (.glb, .gltf or .obj + .mtl + .png) and OUT.landmarks.json");
  app.add_option("--landmarks", o->landmarks, "Landmarks to start from (JSON, as texture --landmarks reads; vertex ids)");
  app.add_option("--projection", o->projection, "Camera: parallel (>= 3 points), perspective (>= 6) or auto")
      ->check(CLI::IsMember({"parallel", "perspective", "auto"}))->capture_default_str();
  app.add_option("--resolution", o->resolution, "Texture width and height")->check(CLI::Range(16, 32768))->capture_default_str();
  app.add_option("--port", o->port, "Port (default: a free one)")->check(CLI::Range(0, 65535));
  app.add_option("--host", o->host, "Address to listen on (127.0.0.1: this machine only)")->capture_default_str();
  app.add_flag("--no-browser", o->no_browser, "Do not open a browser");
  return [o, &g]() {
    if (!o->output.empty()) {
      const auto fmt = io::mesh_format_from_path(o->output);
      if (!fmt || (*fmt != io::MeshFormat::obj && *fmt != io::MeshFormat::glb && *fmt != io::MeshFormat::gltf))
        throw UsageError(o->output, "-o: a textured mesh is written as .glb, .gltf or .obj");
    }
    if (!o->landmarks.empty() && o->mesh.empty()) throw UsageError(o->landmarks, "--landmarks needs a MESH to refer to");
    auto s = std::make_shared<MapSession>();
    s->output = o->output, s->projection = o->projection, s->resolution = o->resolution;
    if (!o->mesh.empty()) {
      checked_name(o->mesh, mesh_types, "mesh");
      io::ReadReport rr;
      Mesh mesh = checked_mesh(io::read_mesh(o->mesh, &rr), o->mesh);
      for (const std::string& w : rr.warnings) print_warning(w);
      set_mesh(*s, std::move(mesh), fs::path(o->mesh).filename().string(), o->mesh);
    }
    if (!o->photo.empty()) {
      checked_name(o->photo, photo_types, "photo");
      set_photo(*s, checked_photo(io::read_image(o->photo), o->photo), fs::path(o->photo).filename().string(), o->photo);
    }
    if (!o->landmarks.empty()) {
      s->start_landmarks = io::read_landmarks(o->landmarks);
      for (const io::LandmarkEntry& e : s->start_landmarks)
        if (e.vertex < 0 || size_t(e.vertex) >= s->mesh.positions.size())
          throw Error(o->landmarks, "the map page takes vertex landmarks of the mesh (vertex 0.." +
                                        std::to_string(s->mesh.positions.size() - 1) + ")");
    }
    char tmpl[] = "/tmp/texforge_map_XXXXXX";
    if (const char* dir = ::mkdtemp(tmpl)) s->tmp = dir;
    else throw Error(std::string("cannot create a temporary folder: ") + std::strerror(errno));
    struct TmpGuard {
      fs::path p;
      ~TmpGuard() {
        std::error_code ec;
        fs::remove_all(p, ec);
      }
    } guard{s->tmp};

    const web::ViewerPage page = web::embedded_viewer_page();
    web::Site site;
    site["/index.html"] = {web::content_type_for("html"), std::string(page.index_html), ""};
    site["/viewer.js"] = {web::content_type_for("js"), std::string(page.viewer_js), ""};
    site["/views.json"] = {web::content_type_for("json"), "{\"mode\": \"map\", \"api\": \"api/\"}\n", ""};
    web::Api api;
    api.handle = [s](const web::HttpRequest& r, const std::string& path, std::string_view body) { return handle(*s, r, path, body); };
    web::HttpServer server(site, {o->host, o->port}, api);
    struct sigaction sa {};
    sa.sa_handler = on_map_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    signal(SIGPIPE, SIG_IGN);
    std::printf("texforge map: serving at %s (Ctrl-C to stop)\n", server.url().c_str());
    std::fflush(stdout);
    if (!o->no_browser) open_browser(server.url(), "map");
    server.run(map_stop);
    while (::waitpid(-1, nullptr, WNOHANG) > 0) {
    }
    if (!g.quiet) std::fprintf(stderr, "texforge map: stopped\n");
    return 0;
  };
}

}  // namespace texforge::cli
