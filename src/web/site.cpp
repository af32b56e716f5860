// views.json, the site map and the static export of `texforge view` (see site.hpp).
#include "web/site.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>

#include "core/base64.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"

namespace texforge::web {

namespace fs = std::filesystem;

ThreeCamera three_camera(const Camera& c) {
  // three.js cameras look down -Z with +Y up; OpenCV's look down +z with +y down. The camera-to-
  // world rotation is R^T, so three's axes in world are: x = R row 0, y = -R row 1, z = -R row 2.
  const auto& R = c.R;
  const double m[3][3] = {{R[0], -R[3], -R[6]}, {R[1], -R[4], -R[7]}, {R[2], -R[5], -R[8]}};  // m[i][j]: axis j, component i
  // Rotation matrix -> unit quaternion (the branch on the largest diagonal term keeps it stable).
  double x, y, z, w;
  const double tr = m[0][0] + m[1][1] + m[2][2];
  if (tr > 0) {
    const double s = 0.5 / std::sqrt(tr + 1.0);
    w = 0.25 / s, x = (m[2][1] - m[1][2]) * s, y = (m[0][2] - m[2][0]) * s, z = (m[1][0] - m[0][1]) * s;
  } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
    const double s = 2.0 * std::sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]);
    w = (m[2][1] - m[1][2]) / s, x = 0.25 * s, y = (m[0][1] + m[1][0]) / s, z = (m[0][2] + m[2][0]) / s;
  } else if (m[1][1] > m[2][2]) {
    const double s = 2.0 * std::sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]);
    w = (m[0][2] - m[2][0]) / s, x = (m[0][1] + m[1][0]) / s, y = 0.25 * s, z = (m[1][2] + m[2][1]) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]);
    w = (m[1][0] - m[0][1]) / s, x = (m[0][2] + m[2][0]) / s, y = (m[1][2] + m[2][1]) / s, z = 0.25 * s;
  }
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  ThreeCamera t;
  t.position = camera_center(c);
  t.quaternion = {x / n, y / n, z / n, w / n};
  t.fov_degrees = 2.0 * std::atan(0.5 * c.height / c.fy) * 180.0 / M_PI;
  t.aspect = (double(c.width) / c.fx) / (double(c.height) / c.fy);
  return t;
}

bool has_distortion(const Camera& c) { return c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0; }

bool glb_uses_draco(std::string_view glb) {
  if (glb.size() < 20 || glb.substr(0, 4) != "glTF" || glb.substr(16, 4) != "JSON") return false;
  uint32_t len = 0;
  std::memcpy(&len, glb.data() + 12, 4);  // little-endian, as glTF requires (and x86/ARM are)
  const std::string_view json = glb.substr(20, std::min<size_t>(len, glb.size() - 20));
  return json.find("\"KHR_draco_mesh_compression\"") != std::string_view::npos;
}

Image presented_photo(const Image& photo, const Image& mask, const Camera& camera, std::array<uint8_t, 3> background,
                      bool undistort) {
  if (photo.type != PixelType::u8) throw Error("photo is not 8-bit: cannot matte or undistort it");
  const int w = photo.width, h = photo.height, ch = photo.channels;
  if (!mask.empty() && (mask.width != w || mask.height != h || mask.channels != 1 || mask.type != PixelType::u8))
    throw Error("mask is not a 1-channel 8-bit image of the photo's size");
  // Matted RGB (grey expanded; the photo's own alpha ignored: a mask decides what is the object).
  Image rgb = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0, n = size_t(w) * size_t(h); i < n; ++i) {
    const uint8_t* p = photo.data.data() + i * size_t(ch);
    const int a = mask.empty() ? 255 : mask.data[i];
    for (int c = 0; c < 3; ++c) {
      const int v = ch >= 3 ? p[c] : p[0];
      rgb.data[i * 3 + size_t(c)] = uint8_t((v * a + background[size_t(c)] * (255 - a) + 127) / 255);
    }
  }
  if (!undistort || !has_distortion(camera)) return rgb;
  // Each output (pinhole) pixel samples the photo where the lens put it: distort() of its
  // normalized coordinates, bilinear; outside the photo: the background.
  Image out = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec2d d = distort(camera, {(x + 0.5 - camera.cx) / camera.fx, (y + 0.5 - camera.cy) / camera.fy});
      const double u = d.x * camera.fx + camera.cx - 0.5, v = d.y * camera.fy + camera.cy - 0.5;  // source pixel, centres at integers
      uint8_t* o = out.data.data() + (size_t(y) * size_t(w) + size_t(x)) * 3;
      if (!(u >= -0.5 && v >= -0.5 && u <= w - 0.5 && v <= h - 0.5)) {
        for (int c = 0; c < 3; ++c) o[c] = background[size_t(c)];
        continue;
      }
      const int x0 = std::clamp(int(std::floor(u)), 0, w - 1), y0 = std::clamp(int(std::floor(v)), 0, h - 1);
      const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
      const double a = std::clamp(u - x0, 0.0, 1.0), b = std::clamp(v - y0, 0.0, 1.0);
      const auto at = [&](int px, int py, int c) { return double(rgb.data[(size_t(py) * size_t(w) + size_t(px)) * 3 + size_t(c)]); };
      for (int c = 0; c < 3; ++c)
        o[c] = uint8_t(std::lround((at(x0, y0, c) * (1 - a) + at(x1, y0, c) * a) * (1 - b) + (at(x0, y1, c) * (1 - a) + at(x1, y1, c) * a) * b));
    }
  return out;
}

std::optional<std::array<uint8_t, 3>> uniform_border_colour(const Image& photo) {
  if (photo.empty() || photo.type != PixelType::u8) return std::nullopt;
  std::vector<std::array<uint8_t, 3>> px;
  const auto at = [&](int x, int y) {
    const uint8_t* p = photo.data.data() + (size_t(y) * size_t(photo.width) + size_t(x)) * size_t(photo.channels);
    px.push_back(photo.channels >= 3 ? std::array<uint8_t, 3>{p[0], p[1], p[2]} : std::array<uint8_t, 3>{p[0], p[0], p[0]});
  };
  for (int x = 0; x < photo.width; ++x) at(x, 0), at(x, photo.height - 1);
  for (int y = 1; y < photo.height - 1; ++y) at(0, y), at(photo.width - 1, y);
  std::array<uint8_t, 3> median{};
  for (int c = 0; c < 3; ++c) {
    std::vector<uint8_t> ch;
    for (const auto& p : px) ch.push_back(p[size_t(c)]);
    std::nth_element(ch.begin(), ch.begin() + long(ch.size() / 2), ch.end());
    median[size_t(c)] = ch[ch.size() / 2];
  }
  size_t near = 0;
  for (const auto& p : px) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(p[size_t(c)]) - int(median[size_t(c)])));
    if (d <= 8) ++near;
  }
  if (double(near) < 0.9 * double(px.size())) return std::nullopt;
  return median;
}

std::string views_json(const std::vector<io::CameraView>& views, const std::vector<std::string>& photo_urls,
                       const SiteOptions& options, const std::vector<bool>& undistorted) {
  nlohmann::ordered_json j;
  j["model"] = "model.glb";
  j["snap_degrees"] = options.snap_degrees;
  // look (issue 14): viewer options.
  j["ui"] = options.ui;
  if (!options.start_view.empty()) j["start_view"] = options.start_view;
  // Orbit up: the mean camera up (-y) axis, which for a turntable ring is the turntable's axis.
  Vec3d up{0, 0, 0};
  for (const io::CameraView& v : views) up = up + Vec3d{-v.camera.R[3], -v.camera.R[4], -v.camera.R[5]};
  const double len = std::sqrt(dot(up, up));
  if (views.empty() || len < 0.3 * double(views.size())) up = {0, 1, 0};  // no agreement: glTF's +Y
  else up = up * (1.0 / len);
  j["up"] = {up.x, up.y, up.z};
  j["views"] = nlohmann::ordered_json::array();
  for (size_t i = 0; i < views.size(); ++i) {
    const Camera& c = views[i].camera;
    const ThreeCamera t = three_camera(c);
    nlohmann::ordered_json v;
    v["name"] = views[i].name;
    v["photo"] = photo_urls.at(i);
    v["width"] = c.width, v["height"] = c.height;
    v["fx"] = c.fx, v["fy"] = c.fy, v["cx"] = c.cx, v["cy"] = c.cy;
    v["position"] = {t.position.x, t.position.y, t.position.z};
    v["quaternion"] = {t.quaternion[0], t.quaternion[1], t.quaternion[2], t.quaternion[3]};
    v["fov"] = t.fov_degrees, v["aspect"] = t.aspect;
    // look (issue 14): the page undistorts the photo into this pinhole camera's image.
    // (the embed serves them undistorted already: "undistorted" instead)
    if (i < undistorted.size() && undistorted[i]) v["undistorted"] = true;
    else if (has_distortion(c)) v["dist"] = {c.k1, c.k2, c.p1, c.p2, c.k3};
    j["views"].push_back(std::move(v));
  }
  return j.dump(1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";  // names may not be UTF-8
}

Site viewer_site(const ViewerPage& page, std::string model_glb, const io::CameraSet& cameras, const SiteOptions& options) {
  Site site;
  site["/index.html"] = {content_type_for("html"), std::string(page.index_html), ""};
  site["/viewer.js"] = {content_type_for("js"), std::string(page.viewer_js), ""};
  site["/model.glb"] = {content_type_for("glb"), std::move(model_glb), ""};
  if (glb_uses_draco(site["/model.glb"].bytes)) {
    if (page.draco_wasm.empty()) throw Error("the model uses Draco and this texforge was built without three's Draco decoder");
    site["/draco/draco_wasm_wrapper.js"] = {content_type_for("js"), std::string(page.draco_js), ""};
    site["/draco/draco_decoder.wasm"] = {"application/wasm", std::string(page.draco_wasm), ""};
  }
  if (!options.mask_paths.empty() && options.mask_paths.size() != cameras.views.size())
    throw Error("viewer: " + std::to_string(options.mask_paths.size()) + " masks for " + std::to_string(cameras.views.size()) + " photos");
  std::vector<std::string> urls;
  std::vector<bool> undistorted(cameras.views.size(), false);
  for (size_t i = 0; i < cameras.views.size(); ++i) {
    const io::CameraView& v = cameras.views[i];
    if (v.image_path.empty()) throw Error("camera '" + v.name + "' has no image");
    char num[24];
    std::snprintf(num, sizeof num, "%03zu", i);
    std::string ext = extension_of(v.image_path);
    Resource r;
    const std::string mask = options.mask_paths.empty() ? "" : options.mask_paths[i];
    undistorted[i] = options.undistort_photos && has_distortion(v.camera);
    if (!mask.empty() || undistorted[i]) {  // matted and/or undistorted here, once
      const Image photo = io::read_image(v.image_path);
      Image m;
      if (!mask.empty()) {
        const Image raw = io::read_image(mask);
        if (raw.width != photo.width || raw.height != photo.height || raw.type != PixelType::u8)
          throw Error(mask, "mask is not an 8-bit image of its photo's size (" + std::to_string(photo.width) + "x" +
                                std::to_string(photo.height) + ")");
        m = make_image(raw.width, raw.height, 1, PixelType::u8, ColorSpace::srgb);
        const int pick = raw.channels == 2 || raw.channels == 4 ? raw.channels - 1 : 0;  // alpha, else the first channel
        for (size_t k = 0, n = size_t(raw.width) * size_t(raw.height); k < n; ++k)
          m.data[k] = raw.data[k * size_t(raw.channels) + size_t(pick)];
      }
      Image shown;
      try {
        shown = presented_photo(photo, m, v.camera, options.photo_background, undistorted[i]);
      } catch (const Error& e) {
        throw Error(v.image_path, e.message());
      }
      const bool jpeg = ext == "jpg" || ext == "jpeg";
      const std::vector<uint8_t> bytes = jpeg ? io::encode_jpeg(shown, 92) : io::encode_image(shown, ".png");
      r.bytes.assign(bytes.begin(), bytes.end());
      ext = jpeg ? "jpg" : "png";
    } else if (ext == "jpg" || ext == "jpeg" || ext == "png" || ext == "webp" || ext == "bmp" || ext == "gif") {
      r.file = v.image_path;
      if (!fs::is_regular_file(v.image_path)) throw Error(v.image_path, "photo not found");
    } else {
      const std::vector<uint8_t> png = io::encode_image(io::read_image(v.image_path), ".png");
      r.bytes.assign(png.begin(), png.end());
      ext = "png";
    }
    r.content_type = content_type_for(ext);
    urls.push_back("photos/" + std::string(num) + "." + ext);
    site["/" + urls.back()] = std::move(r);
  }
  site["/views.json"] = {content_type_for("json"), views_json(cameras.views, urls, options, undistorted), ""};
  return site;
}

void export_site(const Site& site, const std::string& dir) {
  const fs::path out(dir);
  if (out.empty()) throw Error("--export needs a folder");
  std::error_code ec;
  if (fs::exists(out) && !fs::is_empty(out, ec) &&
      !(fs::exists(out / "views.json") && fs::exists(out / "index.html")))
    throw Error(dir, "exists and is not a texforge view export (no views.json + index.html): not replacing it");
  const fs::path tmp = out.string() + ".tmp";
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    for (const auto& [path, r] : site) {
      const fs::path file = tmp / path.substr(1);
      fs::create_directories(file.parent_path());
      if (r.file.empty()) {
        write_file_atomic(file.string(), r.bytes.data(), r.bytes.size());
      } else {
        fs::copy_file(r.file, file, fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error(r.file, "cannot copy to " + file.string() + ": " + ec.message());
      }
    }
    // Swap in: the old export (if any) moves aside, the new one takes its name, the old is removed.
    const fs::path old = out.string() + ".old";
    fs::remove_all(old);
    if (fs::exists(out)) fs::rename(out, old);
    fs::rename(tmp, out);
    fs::remove_all(old);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace texforge::web

// ---- embed (see site.hpp) ----

namespace texforge::web {

namespace {

std::string html_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string data_script(std::string_view bytes) {
  return "texforgeData(document.currentScript.src,\"" + encode_base64(bytes) + "\");\n";
}

std::string embed_snippet(const EmbedOptions& o, bool presentation) {
  const std::string alt = html_escape(o.alt);
  std::string s = "<texforge-model src=\"model.glb\" poster=\"poster.png\" alt=\"" + alt + "\"\n" +
                  "                camera-orbit=\"" + number(o.azimuth) + " " + number(o.elevation) + " " + number(o.distance) +
                  "\" background=\"" + html_escape(o.background) + "\"";
  if (o.auto_rotate) s += " auto-rotate";
  if (presentation) s += " presentation=\"views.json\"";
  s += "\n                style=\"aspect-ratio: " + std::to_string(o.poster_width) + " / " + std::to_string(o.poster_height) + "\">\n";
  s += "  <img slot=\"poster\" src=\"poster.png\" alt=\"" + alt + "\" width=\"" + std::to_string(o.poster_width) +
       "\" height=\"" + std::to_string(o.poster_height) + "\" style=\"width: 100%; height: auto; display: block\">\n";
  s += "</texforge-model>\n<script src=\"texforge-embed.js\" defer></script>\n";
  return s;
}

Site embed_site(const ViewerPage& page, std::string model_glb, const io::CameraSet& cameras, const SiteOptions& options,
                const EmbedOptions& embed) {
  if (embed.poster_png.empty()) throw Error("embed: no poster image");
  if (page.embed_js.empty()) throw Error("embed: this texforge was built without the embed bundle (texforge-embed.js)");
  SiteOptions o = options;
  o.undistort_photos = true;  // from file:// the element cannot read a photo's pixels to undistort it
  o.photo_background = embed.background_rgb;
  Site site = viewer_site(page, std::move(model_glb), cameras, o);
  site.erase("/viewer.js");
  for (const char* f : {"/draco/draco_wasm_wrapper.js", "/draco/draco_decoder.wasm"})
    if (site.count(f)) site[std::string(f) + ".js"] = {content_type_for("js"), data_script(site[f].bytes), ""};
  site["/texforge-embed.js"] = {content_type_for("js"), std::string(page.embed_js), ""};
  site["/model.glb.js"] = {content_type_for("js"), data_script(site["/model.glb"].bytes), ""};
  site["/views.json.js"] = {content_type_for("js"), data_script(site["/views.json"].bytes), ""};
  site["/poster.png"] = {content_type_for("png"), embed.poster_png, ""};
  const std::string snippet = embed_snippet(embed, !cameras.views.empty());
  site["/snippet.html"] = {content_type_for("html"), snippet, ""};
  std::string index =
      "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>" + html_escape(embed.alt) + " - texforge embed demo</title>\n<link rel=\"icon\" href=\"data:,\">\n"
      "<style>\n"
      "  body { margin: 0; font: 15px/1.5 system-ui, sans-serif; color: #222; background: #fafafa; }\n"
      "  main { max-width: 960px; margin: 0 auto; padding: 24px; display: grid; grid-template-columns: minmax(0, 3fr) minmax(0, 2fr); gap: 24px; }\n"
      "  @media (max-width: 700px) { main { grid-template-columns: 1fr; } }\n"
      "  texforge-model { border-radius: 8px; box-shadow: 0 1px 6px rgba(0,0,0,0.15); }\n"
      "  texforge-model:not(:defined) { display: block; overflow: hidden; }\n"
      "  pre { background: #fff; border: 1px solid #ddd; padding: 8px; white-space: pre-wrap; overflow-wrap: anywhere; font-size: 12px; }\n"
      "  .note { color: #666; font-size: 13px; }\n"
      "</style>\n</head>\n<body>\n<main>\n<div>\n" +
      snippet +
      "</div>\n<div>\n<h1>" + html_escape(embed.alt) + "</h1>\n"
      "<p>Drag to turn it, scroll or pinch to zoom; with the keyboard: Tab to the model, arrows turn it, + and - zoom, "
      "Home goes back.</p>\n"
      "<p class=\"note\">This page was written by <code>texforge view --export DIR --embed</code>. To put the model on "
      "your own page, copy texforge-embed.js, model.glb, model.glb.js, poster.png" +
      std::string(cameras.views.empty() ? "" : ", views.json, views.json.js, photos/") +
      " next to it and paste:</p>\n<pre>" + html_escape(snippet) + "</pre>\n"
      "<p class=\"note\">Opened from a file (file://), browsers refuse to let the page read model.glb; the element then "
      "loads model.glb.js, the same bytes as a script.</p>\n</div>\n</main>\n</body>\n</html>\n";
  site["/index.html"] = {content_type_for("html"), std::move(index), ""};
  return site;
}

}  // namespace texforge::web
