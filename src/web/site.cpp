// views.json, the site map and the static export of `texforge view` (see site.hpp).
#include "web/site.hpp"

#include <cmath>
#include <cstdio>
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

std::string views_json(const std::vector<io::CameraView>& views, const std::vector<std::string>& photo_urls,
                       const SiteOptions& options) {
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
    if (c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0) v["dist"] = {c.k1, c.k2, c.p1, c.p2, c.k3};
    j["views"].push_back(std::move(v));
  }
  return j.dump(1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";  // names may not be UTF-8
}

Site viewer_site(const ViewerPage& page, std::string model_glb, const io::CameraSet& cameras, const SiteOptions& options) {
  Site site;
  site["/index.html"] = {content_type_for("html"), std::string(page.index_html), ""};
  site["/viewer.js"] = {content_type_for("js"), std::string(page.viewer_js), ""};
  site["/model.glb"] = {content_type_for("glb"), std::move(model_glb), ""};
  std::vector<std::string> urls;
  for (size_t i = 0; i < cameras.views.size(); ++i) {
    const io::CameraView& v = cameras.views[i];
    if (v.image_path.empty()) throw Error("camera '" + v.name + "' has no image");
    char num[24];
    std::snprintf(num, sizeof num, "%03zu", i);
    std::string ext = extension_of(v.image_path);
    Resource r;
    if (ext == "jpg" || ext == "jpeg" || ext == "png" || ext == "webp" || ext == "bmp" || ext == "gif") {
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
  site["/views.json"] = {content_type_for("json"), views_json(cameras.views, urls, options), ""};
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
  Site site = viewer_site(page, std::move(model_glb), cameras, options);
  site.erase("/viewer.js");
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
