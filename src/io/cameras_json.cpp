// JSON cameras (schema in io/cameras.hpp; the mvtex harness's scene.json is an instance), in
// texforge's own convention: K as core/camera.hpp uses it, world-to-camera R and t.
#include <cmath>
#include <filesystem>
#include <ostream>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/camera_formats.hpp"

namespace texforge::io::detail {
namespace {

using nlohmann::json;

// `n` numbers from an array of numbers or an array of rows (3x3); false when the shape is off.
bool numbers(const json& j, double* out, size_t n) {
  if (!j.is_array()) return false;
  size_t k = 0;
  auto put = [&](const json& x) {
    if (!x.is_number() || k >= n) return false;
    out[k++] = x.get<double>();
    return true;
  };
  for (const auto& e : j) {
    if (e.is_array()) {
      for (const auto& x : e)
        if (!put(x)) return false;
    } else if (!put(e)) {
      return false;
    }
  }
  return k == n;
}

int size_field(const json& j, const char* key, int fallback, const std::string& name, const std::string& where) {
  if (!j.contains(key)) return fallback;
  const json& v = j[key];
  if (!v.is_number_integer() || v.get<int64_t>() <= 0 || v.get<int64_t>() > (1 << 20))
    throw Error(name, where + key + " must be a positive integer");
  return int(v.get<int64_t>());
}

}  // namespace

CameraSet parse_json(std::string_view text, const std::string& name, const ImageLookup& lookup) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    if (const size_t p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw Error::at_byte(name, e.byte, "invalid JSON: " + what);
  } catch (const json::exception& e) {  // out_of_range.406: a number beyond double ("1e999")
    std::string what = e.what();
    if (const size_t p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw Error(name, "invalid JSON: " + what);
  }
  if (!doc.is_object() || !doc.contains("images") || !doc["images"].is_array())
    throw Error(name, "expected an object with an \"images\" array");
  const int width = size_field(doc, "width", 0, name, "");
  const int height = size_field(doc, "height", 0, name, "");
  CameraSet set;
  const json& images = doc["images"];
  for (size_t i = 0; i < images.size(); ++i) {
    const json& im = images[i];
    const std::string where = "images[" + std::to_string(i) + "].";
    auto fail = [&](const std::string& what) { return Error(name, where + what); };
    if (!im.is_object()) throw Error(name, "images[" + std::to_string(i) + "] is not an object");
    CameraView view;
    std::string ref;
    if (im.contains("name")) {
      if (!im["name"].is_string()) throw fail("name must be a string");
      view.name = im["name"].get<std::string>();
    }
    if (im.contains("image")) {
      if (!im["image"].is_string()) throw fail("image must be a string");
      ref = im["image"].get<std::string>();
    }
    if (view.name.empty() && ref.empty()) throw fail("needs a name or an image");
    if (ref.empty()) ref = view.name;
    if (view.name.empty()) view.name = ref;
    Camera& c = view.camera;
    c.width = size_field(im, "width", width, name, where);
    c.height = size_field(im, "height", height, name, where);
    if (c.width == 0 || c.height == 0) throw fail("no width/height (per image or at the top level)");
    double K[9], R[9], t[3], dist[5] = {0, 0, 0, 0, 0};
    if (!im.contains("K") || !numbers(im["K"], K, 9)) throw fail("K must be 3x3 numbers");
    if (!im.contains("R") || !numbers(im["R"], R, 9)) throw fail("R must be 3x3 numbers");
    if (!im.contains("t") || !numbers(im["t"], t, 3)) throw fail("t must be 3 numbers");
    if (im.contains("dist")) {
      const json& d = im["dist"];
      if (!d.is_array() || d.size() > 5 || !numbers(d, dist, d.size())) throw fail("dist must be up to 5 numbers [k1 k2 p1 p2 k3]");
    }
    if (const std::string p = intrinsics_from_K(K, 0, c); !p.empty()) throw fail(p);
    for (int k = 0; k < 9; ++k) c.R[size_t(k)] = R[k];
    c.t = {t[0], t[1], t[2]};
    c.k1 = dist[0], c.k2 = dist[1], c.p1 = dist[2], c.p2 = dist[3], c.k3 = dist[4];
    if (const std::string p = camera_problem(c); !p.empty()) throw fail(p);
    const ImageInfo info = lookup(ref, name, 0);
    if (!info.path.empty() && (info.width != c.width || info.height != c.height)) {
      throw fail("image " + info.path + " is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                 " but the camera is " + std::to_string(c.width) + "x" + std::to_string(c.height));
    }
    view.image_path = info.path;
    set.views.push_back(std::move(view));
  }
  return set;
}

void write_json(const CameraSet& set, const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  json doc;
  doc["format"] = "texforge-cameras-1";
  doc["convention"] =
      "x_cam = R X + t (world to camera), OpenCV axes (x right, y down, z forward); centre of the top-left pixel "
      "at (0.5, 0.5); dist = OpenCV k1 k2 p1 p2 k3";
  json images = json::array();
  for (const auto& v : set.views) {
    const Camera& c = v.camera;
    json im;
    im["name"] = v.name;
    im["image"] = image_reference(v, dir);
    im["width"] = c.width;
    im["height"] = c.height;
    im["K"] = json::array({json::array({c.fx, 0.0, c.cx}), json::array({0.0, c.fy, c.cy}), json::array({0.0, 0.0, 1.0})});
    im["R"] = json::array({json::array({c.R[0], c.R[1], c.R[2]}), json::array({c.R[3], c.R[4], c.R[5]}),
                           json::array({c.R[6], c.R[7], c.R[8]})});
    im["t"] = json::array({c.t.x, c.t.y, c.t.z});
    if (c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0)
      im["dist"] = json::array({c.k1, c.k2, c.p1, c.p2, c.k3});
    images.push_back(std::move(im));
  }
  doc["images"] = std::move(images);
  const std::string text = doc.dump(1) + "\n";
  write_file_atomic(path, text.data(), text.size());
}

}  // namespace texforge::io::detail
