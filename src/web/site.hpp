// texforge web: what `texforge view` serves and exports. The viewer page (web/ in the source tree,
// bundled by esbuild and embedded in the binary), the model as GLB, the photos, and views.json:
// each photographed view's camera converted to what three.js needs.
//
// views.json:
//   { "model": "model.glb", "snap_degrees": 8,
//     "up": [x,y,z],          // world up for orbiting: mean of the cameras' up (-y) axes, else +Y
//     "views": [ { "name", "photo": "photos/000.jpg", "width", "height",
//                  "fx", "fy", "cx", "cy",      // pixels, top-left pixel centre at (0.5, 0.5)
//                  "position": [x,y,z],         // camera centre, world (= model) coordinates
//                  "quaternion": [x,y,z,w],     // three.js camera orientation (looks down -Z, +Y up)
//                  "fov": deg, "aspect": a,     // vertical fov and fx/fy-corrected aspect
//                  "dist": [k1,k2,p1,p2,k3] } ],  // only for a camera with lens distortion
//     "ui": "full" | "minimal", "start_view": "AZ,EL" | photo name }  // (start_view only when set)
// The GLB's coordinates are the mesh's (texforge writes glTF positions untransformed), so cameras
// that texture or photograph the mesh line up with the model without any further transform.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.hpp"
#include "io/cameras.hpp"
#include "web/http.hpp"

namespace texforge::web {

// An OpenCV-convention camera (core/camera.hpp) as a three.js PerspectiveCamera.
struct ThreeCamera {
  Vec3d position;                  // camera centre
  std::array<double, 4> quaternion;  // x, y, z, w: camera-to-world rotation of three's axes
  double fov_degrees = 0;          // vertical field of view (2 atan(H / 2 fy))
  double aspect = 1;               // (W / fx) / (H / fy): three's frustum aspect
};
ThreeCamera three_camera(const Camera& camera);

// The page files: index.html and the esbuild bundle, embedded in the binary (web/assets).
struct ViewerPage {
  std::string_view index_html, viewer_js;
};
ViewerPage embedded_viewer_page();

struct SiteOptions {
  double snap_degrees = 8;  // presentation mode snaps when the view rests this close to a photo
  // look (issue 14): views.json "ui" (full: the developer panel; minimal: customer mode, no panel)
  // and "start_view" ("AZ,EL" in degrees or a photo's name; written only when set).
  std::string ui = "full";
  std::string start_view;
};

// views.json for these cameras; photo_urls[i] is the site path (without the leading "/") of view i.
std::string views_json(const std::vector<io::CameraView>& views, const std::vector<std::string>& photo_urls,
                       const SiteOptions& options);

// The whole site: page, "/model.glb" (these bytes), "/views.json", "/photos/NNN.ext" for each
// camera's image (JPEG/PNG/WebP/BMP/GIF served from disk as they are; other formats, which
// browsers cannot show, converted to PNG in memory). Throws texforge::Error for a view without an image.
Site viewer_site(const ViewerPage& page, std::string model_glb, const io::CameraSet& cameras,
                 const SiteOptions& options);

// Writes every file of the site into `dir` (created; a previous export there is replaced). Written
// to DIR.tmp first and renamed into place, so `dir` is either the old or the complete new export.
// Refuses a non-empty `dir` that is not a previous export (no views.json + index.html in it).
void export_site(const Site& site, const std::string& dir);

}  // namespace texforge::web
