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
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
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
  std::string_view embed_js;  // <texforge-model> (web/src/embed.js): the embed export's one script
  // three.js's glTF Draco decoder (node_modules/three/examples/jsm/libs/draco/gltf, embedded at
  // build time): served and exported as draco/draco_wasm_wrapper.js + draco/draco_decoder.wasm
  // when the model uses KHR_draco_mesh_compression (texforge optimize --geometry draco).
  std::string_view draco_js, draco_wasm;
};

// Whether a GLB's JSON chunk names KHR_draco_mesh_compression (false for anything not a GLB).
bool glb_uses_draco(std::string_view glb);
ViewerPage embedded_viewer_page();

struct SiteOptions {
  double snap_degrees = 8;  // presentation mode snaps when the view rests this close to a photo
  // look (issue 14): views.json "ui" (full: the developer panel; minimal: customer mode, no panel)
  // and "start_view" ("AZ,EL" in degrees or a photo's name; written only when set).
  std::string ui = "full";
  std::string start_view;
  // One background for photos and 3D (issue 14): mask_paths[i] (empty, or one per view; "" = none)
  // is view i's silhouette (>= 128 = object; alpha when it has one, else its first channel): the
  // photo is served matted over photo_background, which the viewer then takes as its 3D background.
  std::vector<std::string> mask_paths;
  std::array<uint8_t, 3> photo_background{232, 232, 232};  // the viewer's default background (main.js)
  // Photos with lens distortion served undistorted (presented_photo) and their views.json entry
  // without "dist" ("undistorted": true): the embed, which cannot read a photo's pixels from file://.
  bool undistort_photos = false;
};

// The photo as the page shows it: 8-bit grey/RGB(A) -> RGB, matted over `background` with `mask`
// (empty: not matted; else 1 channel, 0..255 = coverage, the photo's size), and, when `undistort`
// and the camera has lens distortion, resampled into the camera's pinhole image (same size and
// fx fy cx cy, bilinear; where the lens saw nothing: `background`). Throws for other pixel types.
Image presented_photo(const Image& photo, const Image& mask, const Camera& camera, std::array<uint8_t, 3> background,
                      bool undistort);

// A photo's backdrop colour: the per-channel median of its border pixels when >= 90% of them lie
// within 8 levels of it (the viewer's borderColour in web/src/presentation.js), else nullopt.
std::optional<std::array<uint8_t, 3>> uniform_border_colour(const Image& photo);

bool has_distortion(const Camera& camera);

// views.json for these cameras; photo_urls[i] is the site path (without the leading "/") of view i.
// undistorted[i] (when given): view i's photo is served undistorted, so its entry has no "dist".
std::string views_json(const std::vector<io::CameraView>& views, const std::vector<std::string>& photo_urls,
                       const SiteOptions& options, const std::vector<bool>& undistorted = {});

// The whole site: page, "/model.glb" (these bytes), "/views.json", "/photos/NNN.ext" for each
// camera's image (JPEG/PNG/WebP/BMP/GIF served from disk as they are; other formats, which
// browsers cannot show, converted to PNG in memory). Throws texforge::Error for a view without an image.
Site viewer_site(const ViewerPage& page, std::string model_glb, const io::CameraSet& cameras,
                 const SiteOptions& options);

// Writes every file of the site into `dir` (created; a previous export there is replaced). Written
// to DIR.tmp first and renamed into place, so `dir` is either the old or the complete new export.
// Refuses a non-empty `dir` that is not a previous export (no views.json + index.html in it).
void export_site(const Site& site, const std::string& dir);

// ---- embed: `texforge view MODEL --export DIR --embed` ----
// A folder a shop copies next to its pages: texforge-embed.js (the <texforge-model> element with
// three.js), model.glb, poster.png, views.json (+ photos/ with cameras: presentation mode),
// snippet.html (the markup to paste) and index.html (a demo page with the snippet in it). Every
// file a page must fetch (model.glb, views.json) also comes as FILE.js, a classic script with the
// bytes in base64, which the element loads instead when the page is opened from file://.
struct EmbedOptions {
  std::string poster_png;        // the poster's PNG bytes (apps render it with texforge render)
  int poster_width = 800, poster_height = 600;
  std::string alt = "3D model";  // the element's text alternative
  double azimuth = 30, elevation = 20, distance = 1.1;  // camera-orbit (texforge render --view's convention)
  std::string background = "#ffffff";  // CSS colour
  std::array<uint8_t, 3> background_rgb{255, 255, 255};  // the same colour: the photos are matted over it
  bool auto_rotate = false;
};

// The snippet: <texforge-model ...> with a slotted poster <img> (shown before the script runs)
// and the <script> tag. `presentation`: whether to name views.json (there are photos).
std::string embed_snippet(const EmbedOptions& options, bool presentation);

// "texforgeData(document.currentScript.src,\"BASE64\");": what embed.js loads from file://.
std::string data_script(std::string_view bytes);


// The embed site (paths as viewer_site's); throws like viewer_site, or for an empty poster.
Site embed_site(const ViewerPage& page, std::string model_glb, const io::CameraSet& cameras, const SiteOptions& options,
                const EmbedOptions& embed);

}  // namespace texforge::web
