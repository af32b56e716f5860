// texforge io: camera files (the calibrated photos that photo texturing projects onto a mesh).
//
// Every reader returns cameras in texforge's convention (core/camera.hpp: OpenCV axes, world-to-
// camera R and t, the centre of the top-left pixel at (0.5, 0.5)), each with the image it belongs
// to, or throws texforge::Error naming the file and, where it applies, the line or byte offset.
// Each image named by the file must exist, and its size (read from its header only) must match
// the camera's; formats that do not store the size (Middlebury, Bundler, MVE) take it from there.
//
// Formats (CameraFormat) and how each maps onto Camera:
//  colmap      COLMAP text model: a folder with cameras.txt + images.txt (or sparse/0/ inside it),
//              or the path of either file. Models SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL,
//              OPENCV, FULL_OPENCV (k4..k6 must be 0). COLMAP's pixel convention is texforge's.
//              Images: NAME looked up in <model>/images, <model>/../images, <model>/../../images,
//              <model>. Written as PINHOLE, OPENCV or FULL_OPENCV + an empty points3D.txt.
//  middlebury  `*_par.txt` / `par.txt`: count, then "name k11..k33 r11..r33 t1 t2 t3" per image.
//              No distortion. Original Middlebury data puts pixel centres at integer coordinates,
//              so by default cx = k13 + 0.5, cy = k23 + 0.5 (and the writer subtracts 0.5); files
//              written in the corner convention (mvtex's par.txt) need PixelCenters::half.
//              Images relative to the par file's folder, or in images/ inside it.
//  bundler     Bundler v0.3 `*.out` + the image list (`list.txt` beside it, `image_list.txt`
//              beside it, or `list.txt` in the folder above; images relative to the list's folder).
//              Camera looks down -z with y up: R and t are flipped to OpenCV axes. fx = fy = f,
//              principal point at the image centre (W/2, H/2), k1 k2 act on normalized
//              coordinates exactly as in OpenCV (Bundler's r(p) = 1 + k1|p|^2 + k2|p|^4 on p = -P/P.z).
//              Cameras with f = 0 (not reconstructed) are skipped with a warning.
//  mve         A folder of MVE / TexRecon `.cam` files, one per image, the image beside it with the
//              same stem (or in image_dir). Line 1: t (3) and R (9, row-major); line 2:
//              f d0 d1 paspect ppx ppy with f = fx / W for landscape images ((W/H)*paspect >= 1),
//              f = fy / H otherwise, paspect = fy/fx, ppx = cx/W, ppy = cy/H (corner convention),
//              d0 d1 = k1 k2. A single `.cam` path reads that one camera.
//  openmvs     OpenMVS `.mvs` scene (binary "MVSI" archive, interface versions 1-7): per image the
//              platform camera (K, R, C relative to the platform) combined with the platform pose.
//              OpenMVS K puts pixel centres at integers (cx = K13 + 0.5); a K normalized by
//              max(W,H) (camera width = height = 0) is scaled back as OpenMVS does. Images
//              relative to the .mvs folder. Uncalibrated images are skipped with a warning.
//              Read only.
//  json        texforge's (and mvtex's scene.json) schema, in texforge's convention:
//                { "width": W, "height": H,             // defaults for every image
//                  "images": [ { "name": "a.jpg",       // required unless "image" is given
//                                "image": "images/a.jpg",  // optional, relative to the .json
//                                "width": W, "height": H,  // optional, override the defaults
//                                "K": [[fx,0,cx],[0,fy,cy],[0,0,1]],  // 3x3 (or 9 numbers)
//                                "R": [[..],[..],[..]],  // 3x3 world-to-camera (or 9 numbers)
//                                "t": [tx,ty,tz],
//                                "dist": [k1,k2,p1,p2,k3] } ] }  // optional, 0-5 numbers
//
// Writers are atomic per file and exact: numbers are written in the shortest form that reads back
// bit-identical, so only the conversions a format forces (COLMAP quaternions, MVE's relative focal
// length, the half-pixel shifts) round, by ~1e-14 px in projection. A camera a format cannot hold
// (distortion in Middlebury, an off-centre principal point in Bundler, ...) is an error, never
// silently approximated.
// Writers record image names and paths only: they never copy images.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/camera.hpp"

namespace texforge::io {

struct CameraView {
  std::string name;        // image name as the file gives it
  std::string image_path;  // resolved image path ("" if the format has no image reference)
  Camera camera;
};

struct CameraSet {
  std::vector<CameraView> views;
  std::vector<std::string> warnings;  // skipped (unregistered) cameras and the like
};

enum class CameraFormat { colmap, middlebury, bundler, mve, openmvs, json };

const char* camera_format_name(CameraFormat format);
// The format `path` holds (see above), looking inside folders; nullopt when it is none of them.
std::optional<CameraFormat> detect_camera_format(const std::string& path);

// Where a format puts the centre of the top-left pixel: integer coordinates (0, 0) or (0.5, 0.5).
enum class PixelCenters { integer, half };

struct CameraReadOptions {
  // Middlebury par.txt only (see above): integer for the original data, half for mvtex scenes.
  PixelCenters middlebury_pixel_centers = PixelCenters::integer;
  // false: a missing image is not an error for the formats that store the image size (COLMAP,
  // JSON): that view gets image_path "" (for rendering from the cameras alone). Formats that take
  // the size from the image still need it.
  bool require_images = true;
};

// Detects the format and reads it. `image_dir` overrides where images are looked up (an image
// named "sub/a.jpg" is tried as image_dir/sub/a.jpg, then image_dir/a.jpg).
CameraSet read_cameras(const std::string& path, const std::string& image_dir = "",
                       const CameraReadOptions& options = {});

// `path` is a folder for colmap and mve (created if needed), a file otherwise (bundler also
// writes list.txt beside it). Throws for openmvs.
void write_cameras(const CameraSet& set, const std::string& path, CameraFormat format,
                   const CameraReadOptions& options = {});

}  // namespace texforge::io
