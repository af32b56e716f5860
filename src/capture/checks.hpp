// capture checks: sanity checks of a capture's inputs (views, silhouettes, cameras) and of what
// its photos saw of the result, as plain functions on plain data, so the CLI, the pipeline and
// the Python module share them.
//
//   std::vector<CaptureFinding> f = check_capture_views(silhouette_views, names);   // before carving
//   CoverageReport c = unseen_coverage(mesh, texture_report.face_view, cameras);       // after texturing
//
// Input checks (each finding names the views / cameras it is about):
//  - views: fewer than `min_views` (3) is an error (a visual hull intersects the silhouettes'
//    cones: with one or two it is a cone or a wedge, not the object); fewer than
//    `recommended_views` (6) a warning (the hull of few views is coarse);
//  - silhouettes: one (nearly) empty, i.e. nothing segmented, is an error (it carves everything it
//    sees: all-black / all-white photos, or a backdrop that is not plain); one (nearly) full, i.e.
//    everything segmented, is an error too (it carves nothing: the hull is the box);
//    object pixels on more than `fill_border` of the image border: the object fills the frame
//    (too close, or the backdrop was taken for object): a warning, an error in more than half of
//    the views (the hull would be bounded by the frames, not the object); object pixels on the
//    border at all (at least `touch_border_pixels` and `touch_border` of it): the object leaves
//    the frame there, a warning (the hull is not carved beyond a view's frame, so those views do
//    not bound the object there; a part outside more than a quarter of the frames is cut by the
//    hull's min_views rule, which the pipeline then says);
//  - cameras: optical axes nearly parallel (the largest angle between two of them below
//    `min_axis_spread_deg`) is an error (the silhouettes' cones are then nearly parallel: the hull
//    is unbounded along them); below `low_axis_spread_deg` a warning. The point the optical axes
//    pass nearest to (least squares, refined without cameras that do not see it): a camera with
//    it behind is an error (every point the hull keeps must be in front of every camera); one
//    that has it outside its image a warning (it bounds nothing there); each names the camera,
//    the distance of its optical axis from the point and the angle off its axis.
// After carving, hull_coverage / check_hull_coverage: silhouettes that disagree (the other views
// carved away what one sees as object) are named.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/capture.hpp"
#include "core/camera.hpp"
#include "core/math.hpp"
#include "core/mesh.hpp"

namespace texforge {

enum class FindingLevel : uint8_t { warning, error };

struct CaptureFinding {
  FindingLevel level = FindingLevel::warning;
  std::string code;           // stable: few_views, empty_silhouette, full_silhouette, fills_frame,
                              // leaves_frame, parallel_axes, narrow_axes, camera_behind, camera_off_target
  std::vector<size_t> views;  // the views / cameras concerned (indices into the input)
  std::string message;        // one line naming them
};

struct CaptureCheckOptions {
  int min_views = 3;
  int recommended_views = 6;
  double empty_fraction = 0.0005;     // silhouette below this share of the image: nothing segmented
  double full_fraction = 0.98;        // above: everything segmented
  double fill_border = 0.5;           // share of the border's pixels on the object: fills the frame
  double touch_border = 0.002;        // share of the border's pixels on the object: leaves the frame
  int touch_border_pixels = 3;        // ... and at least this many
  double min_axis_spread_deg = 10;    // error below
  double low_axis_spread_deg = 40;    // warning below
};

// Where the cameras look: the point nearest (least squares) to the optical axes of the cameras
// that see it (those that have it behind or outside their image are left out and it is solved
// again, twice at most), and per camera how far off it looks.
struct CameraGeometry {
  bool converges = false;             // the axes are not all parallel (a unique nearest point)
  Vec3d point{};                      // the common point (valid when converges)
  double axis_spread_deg = 0;         // largest angle between two optical axes
  std::vector<double> axis_distance;  // per camera: distance of its optical axis from the point
  std::vector<double> off_axis_deg;   // per camera: angle between its axis and the direction to the point
  std::vector<bool> behind, outside;  // per camera: the point is behind it / in front but outside its image
};
CameraGeometry camera_geometry(const std::vector<Camera>& cameras);

// Silhouette statistics of one mask (>= 128 = object).
struct MaskStats {
  double foreground = 0;          // share of the image
  uint64_t border_pixels = 0;     // pixels on the image border
  uint64_t border_object = 0;     // of which object
};
MaskStats mask_stats(const Image& mask);

// The findings, errors first. `names` (one per view, may be empty) name the views; else "view N".
std::vector<CaptureFinding> check_capture_views(const std::vector<SilhouetteView>& views, const std::vector<std::string>& names,
                                                const CaptureCheckOptions& options = {});

// Of `findings`, the views whose silhouette touches the image border (leaves_frame, fills_frame).
std::vector<size_t> views_leaving_frame(const std::vector<CaptureFinding>& findings);

// After carving: per view, the share of its silhouette's pixels that the hull's projection covers
// (the hull rasterized into the view: triangles through the exact camera model at their
// corners, pixel centres inside). Consistent silhouettes give ~1 in every view (the visual hull
// projects onto each silhouette); a view the others carved away gives much less. 1 for an empty
// silhouette.
std::vector<double> hull_coverage(const Mesh& hull, const std::vector<SilhouetteView>& views);

// The mesh rasterized into the camera's image (camera.width x camera.height, 1 channel 8-bit,
// 255 where a pixel centre lies inside a projected triangle; triangles with a corner behind the
// camera are skipped). hull_coverage's and the multi-view consistency's projection.
Image mesh_mask(const Mesh& mesh, const Camera& camera);

// "inconsistent_silhouettes" when some view's coverage is below `min_coverage`: a warning, an
// error when the median view's is below `error_median` (the hull then is a remnant, not the object).
struct ConsistencyOptions {
  double min_coverage = 0.8;
  double error_median = 0.5;
};
std::vector<CaptureFinding> check_hull_coverage(const std::vector<double>& coverage, const std::vector<std::string>& names,
                                                const ConsistencyOptions& options = {});

// What the photos saw of a textured mesh. `face_view` per face: 0 = seen by no photo (as
// PhotoTextureReport::face_view). Unseen faces are placed by their normal against the ring's
// up axis (the mean of the cameras' image-up directions when they agree, else the normal of the
// camera centres' plane pointing away from the mean viewing direction): bottom (cos < -0.5),
// top (> 0.5) or side.
struct CoverageReport {
  uint32_t faces = 0, faces_unseen = 0;
  double area = 0, area_unseen = 0;
  double bottom = 0, top = 0, side = 0;  // unseen area in each place, as shares of the whole area
  bool has_up = false;                   // an up axis was found
  Vec3d up{0, 0, 0};
  double unseen_fraction() const { return area > 0 ? area_unseen / area : 0; }
};
CoverageReport unseen_coverage(const Mesh& mesh, const std::vector<uint32_t>& face_view, const std::vector<Camera>& cameras);

// "23% of the surface area no photo sees (bottom 20%, sides 3%): ..." when the unseen share is
// above `threshold`, else empty.
std::string coverage_warning(const CoverageReport& coverage, double threshold);

}  // namespace texforge
